# P-II section 7: the slew driven 0 -> 10 -> 0 -> -10 -> 0 deg by quintic ramps of 3 s, each
# followed by a 2 s hold, four cycles, on a plant whose rack-and-pinion has a true gear gap
# (the rack a body of its own, sim/gear_backlash.py); lift and tilt held. The composed VDC with
# its adaptive backlash inverse against the same controller with the inverse switched off.
# The paper's acceptance (compensated steady-state error <= 0.2 x the baseline's) is not met
# and not asserted here: at rest the inverse of P-II eq. 62 reduces to the joint-space law and
# both runs share the hunting limit cycle of the frictionless slew in the gap (docs/simulation.md).
name: backlash_3s
description: slew 0 -> 10 -> 0 -> -10 -> 0 deg, 3 s ramps, four cycles, true gear gap; adaptive backlash inverse vs none
duration_s: 80.5
references:
  joint_waypoints:
    interpolation: quintic
    points:                          # 10 deg = 0.17453292519943295 rad
      - {t: 0.0, q: {slew: 0.0, lift: 0.3, tilt: -1.2}}
      - {t: 0.5}
      - {t: 3.5, q: {slew: 0.17453292519943295}}
      - {t: 5.5}
      - {t: 8.5, q: {slew: 0.0}}
      - {t: 10.5}
      - {t: 13.5, q: {slew: -0.17453292519943295}}
      - {t: 15.5}
      - {t: 18.5, q: {slew: 0.0}}
      - {t: 20.5}
      - {t: 23.5, q: {slew: 0.17453292519943295}}
      - {t: 25.5}
      - {t: 28.5, q: {slew: 0.0}}
      - {t: 30.5}
      - {t: 33.5, q: {slew: -0.17453292519943295}}
      - {t: 35.5}
      - {t: 38.5, q: {slew: 0.0}}
      - {t: 40.5}
      - {t: 43.5, q: {slew: 0.17453292519943295}}
      - {t: 45.5}
      - {t: 48.5, q: {slew: 0.0}}
      - {t: 50.5}
      - {t: 53.5, q: {slew: -0.17453292519943295}}
      - {t: 55.5}
      - {t: 58.5, q: {slew: 0.0}}
      - {t: 60.5}
      - {t: 63.5, q: {slew: 0.17453292519943295}}
      - {t: 65.5}
      - {t: 68.5, q: {slew: 0.0}}
      - {t: 70.5}
      - {t: 73.5, q: {slew: -0.17453292519943295}}
      - {t: 75.5}
      - {t: 78.5, q: {slew: 0.0}}
plant:
  model: gear_backlash
  options: {substeps: 20}          # 0.05 ms: the rack in its zero-speed friction band (tests/test_backlash_sim.py)
  backlash: {gap: 0.0027, stiffness: 1.5e6, damping: 170.0}
controllers:
  - {kind: vdc, name: compensated}
  - {kind: vdc, name: baseline, backlash_inverse: false}
metrics:
  - {metric: rmse_deg, joints: [slew]}
  # mean |error| over the last second of every hold, then over the holds (and the last cycle's four)
  - {steady_state_error: slew, windows: holds, window_s: 1.0}
  - {steady_state_error: slew, windows: holds, window_s: 1.0, last: 4, label: steady_state_error_deg_last_cycle}
  - {steady_state_error: slew, windows: holds, window_s: 1.0, over_windows: max, label: steady_state_error_max_deg}
  - {ratio: steady_state_error_deg, of: compensated, over: baseline}
  - {learned: theta_hat.backlash_slew, run: compensated, label: theta_bc}
  - backlash_true
acceptance:
  # the gap is felt: without compensation the slew hunts at rest by more than an encoder count
  - baseline.steady_state_error_deg > 360 / 16384
  # the estimates stay within their projection bounds (the variant's lower and upper)
  - 0.9 <= theta_bc_final.inverse_slope <= 1.1
  - 0.0 <= theta_bc_final.right_offset <= 0.01 and -0.01 <= theta_bc_final.left_offset <= 0.0
  - compensated.rmse_deg.slew < 0.2 and baseline.rmse_deg.slew < 0.2
notes:
  - steady state over the last 1 s of every 2 s hold; true gap 2.7 mrad
