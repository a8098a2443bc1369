# A payload picked up and dropped: the arm holds a pose, 150 kg is hooked on at the TCP at
# t = 3 s and released at t = 8 s. The plant's load changes between two control periods; the
# controllers are not told. The composed VDC with its adaptation off against the same
# controller with every adaptation group on: the tilt boom's learned mass climbs toward the
# load until its projection bound (1.5x nominal, 81.9 kg) and halves the loaded lift error.
# After the drop the adaptive run's lift joint goes into a growing oscillation
# (dropped_error_deg.vdc_adapt, max_error_deg.vdc_adapt.lift): a finding of this experiment.
# It comes from the adaptation's dynamics, not from the learned values or the plant: the
# non-adaptive VDC returns to its unloaded error, and a non-adaptive VDC given the learned
# tilt-boom parameters holds the unloaded arm at 0.007 deg (measured, not a shipped run).
name: payload_pickup
description: hold a pose, 150 kg picked up at the TCP at 3 s and dropped at 8 s; VDC adaptation off vs on
duration_s: 10.0
initial_q: {slew: 0.0, lift: 0.3, tilt: -1.2}
tcp: {link: tilt_boom, offset: [1.6, 0.0, 0.0]}
references:
  tcp_waypoints:
    relative: true            # offsets from the TCP at the start pose: a hold
    solve: [lift, tilt]
    axes: [x, z]
    points:
      - {t: 0.0}
payload:
  at: tcp
  events:
    - {t_s: 3.0, mass_kg: 150.0}
    - {t_s: 8.0, mass_kg: 0.0}
controllers:
  - {kind: vdc, name: vdc}
  - {kind: vdc, name: vdc_adapt, adapt: true}
metrics:
  - rmse_deg
  - max_error_deg
  - tcp_error_rms_mm
  - tcp_error_max_mm
  - {learned: theta_hat.tilt_boom, run: vdc_adapt, label: tilt_boom_theta}
  - {steady_state_error: lift, windows: [[2.0, 3.0]], label: unloaded_error_deg}   # mean |q_d - q| [deg]
  - {steady_state_error: lift, windows: [[7.0, 8.0]], label: loaded_error_deg}
  - {steady_state_error: lift, windows: [[9.0, 10.0]], label: dropped_error_deg}
acceptance:
  - loaded_error_deg.vdc > 10 * unloaded_error_deg.vdc           # the pickup is felt
  - loaded_error_deg.vdc_adapt < 0.7 * loaded_error_deg.vdc      # adaptation learns part of it
  - tilt_boom_theta_final.m > 70.0                               # nominal 54.6 kg: moved toward the load
  - dropped_error_deg.vdc < 2 * unloaded_error_deg.vdc           # back after the drop
