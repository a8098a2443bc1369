# A first scenario for your own crane: slew, lift and tilt to a new pose in 4 s and hold.
# It names joints only, so it runs on any variant with joints slew, lift and tilt.
name: lift_and_slew
description: slew, lift and tilt to a new pose in one 4 s quintic move, VDC against joint P control
duration_s: 8.0
references:
  joint_waypoints:
    interpolation: quintic
    points:
      - {t: 0.0, q: {slew: 0.0, lift: 0.3, tilt: -0.5}}
      - {t: 4.0, q: {slew: 0.4, lift: 0.6, tilt: -0.2}}
controllers: [vdc, p_baseline]
metrics: [rmse_deg, max_error_deg]
acceptance:
  - vdc.rmse_deg.lift < 0.5 * p_baseline.rmse_deg.lift
