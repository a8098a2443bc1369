# P-II section 7: the slew driven 0 -> 10 -> 0 -> -10 -> 0 deg by quintic ramps of 3 s, each
# followed by a 2 s hold, four cycles, on the P-II rig (hiab033_backlash: the 90 kg gripper with
# its 150 kg load) whose rack-and-pinion has a true gear gap (the rack a body of its own,
# sim/gear_backlash.py) and whose slew bearing has Coulomb + Stribeck friction; lift and tilt
# held. The composed VDC with its adaptive backlash inverse against the same controller with
# the inverse switched off. The bearing friction, 130 N m, makes the baseline's steady-state
# error P-II's 0.1 deg on the 6 s file (P-II Fig. 6; 140 N m gave 0.112 deg there, 0.123 on the
# 3 s file; P-II reports no value); the offsets' adaptation rate is the one whose estimates stop
# growing within the four cycles (P-II Fig. 5). Sweep and reasons: docs/results.md.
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
  backlash:
    gap: 0.0027
    stiffness: 1.5e6
    damping: 170.0
    bearing_friction: {coulomb: 130.0, stribeck_ratio: 1.3, stribeck_velocity: 0.01}
controllers:
  # offsets c_r, c_l: adaptation rate 1e5 (rho_i Ts = rate x 0.005^2 x 1 ms, kinds/backlash.py), the
  # slope 1/m held: with the shipped rate 1e-2 the offsets learn 1e-8 rad in four cycles; at 3e3
  # and 1e4 they still grow in the fourth cycle (benchmarks/p2_backlash.py --rate ...)
  - kind: vdc
    name: compensated
    params: {references.backlash_slew_rate_dt: [0.0, 2.5e-3, 2.5e-3]}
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
  # the gap and the friction are felt: without compensation the slew stops short by more than a count
  - baseline.steady_state_error_deg > 360 / 16384
  # the estimates stay within their projection bounds (the variant's lower and upper)
  - 0.9 <= theta_bc_final.inverse_slope <= 1.1
  - 0.0 <= theta_bc_final.right_offset <= 0.01 and -0.01 <= theta_bc_final.left_offset <= 0.0
  # issue 14: compensated below baseline on both errors (P-II's 0.2x and the learned gap: tests/test_p2_backlash.py)
  - compensated.steady_state_error_deg < baseline.steady_state_error_deg
  - compensated.rmse_deg.slew < baseline.rmse_deg.slew and compensated.rmse_deg.slew < 0.2
notes:
  - steady state over the last 1 s of every 2 s hold; true gap 2.7 mrad, slew-bearing Coulomb friction 130 N m
