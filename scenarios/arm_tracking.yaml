# Multi-joint quintic moves out and back (the reference work's joint tracking experiments):
# the composed VDC against joint P control of the valves on the nominal plant, then VDC on a
# plant off by 0.9-1.1x (the robustness tests of the XS 031 study) with adaptation off and on.
name: arm_tracking
description: slew, lift and tilt out and back in 3 s quintic moves; VDC vs P control, and VDC on a mismatched plant
duration_s: 9.0
references:
  joint_waypoints:
    interpolation: quintic
    points:
      - {t: 0.0, q: {slew: 0.0, lift: 0.3, tilt: -1.2}}
      - {t: 1.0}
      - {t: 4.0, q: {slew: 0.4, lift: 0.7, tilt: -0.7}}
      - {t: 5.0}
      - {t: 8.0, q: {slew: 0.0, lift: 0.3, tilt: -1.2}}
controllers:
  - vdc
  # gains: the best of a sweep of k_p in {2, 4, 5, 6, 8, 10, 12, 15, 20, 40} per joint on the
  # nominal plant (lowest RMSE without a limit cycle at rest)
  - {kind: p_baseline, name: baseline, gains: {slew: 5.0, lift: 10.0, tilt: 12.0}}
  # heavier, less friction, a faster valve, a softer oil than the controller's model
  - kind: vdc
    name: vdc_mismatch
    plant: {mass_scale: 1.1, friction_scale: 0.9, valve_scale: 1.05, bulk_modulus_scale: 0.95}
  - kind: vdc
    name: vdc_mismatch_adapt
    adapt: true
    plant: {mass_scale: 1.1, friction_scale: 0.9, valve_scale: 1.05, bulk_modulus_scale: 0.95}
metrics:
  - rmse_deg
  - {ratio: rmse_deg, of: vdc, over: baseline}
acceptance:
  - vdc.rmse_deg.slew < 0.5 * baseline.rmse_deg.slew
  - vdc.rmse_deg.lift < 0.5 * baseline.rmse_deg.lift
  - vdc.rmse_deg.tilt < 0.5 * baseline.rmse_deg.tilt
