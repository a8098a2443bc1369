# P-IV Fig. 5: quintic wrist orientation moves with the arm tip held. Each wrist joint peaks at
# 60, 20, 60 deg/s (a quintic's peak speed is 1.875 x its mean: strokes of 96, 32, 96 deg in 3 s).
name: wrist_fixed_tip
description: wrist roll, pitch, rotate out and back at up to 60, 20, 60 deg/s, arm held, wrist gear gaps (P-IV Fig. 5)
duration_s: 9.0
references:
  joint_waypoints:
    interpolation: quintic
    points:
      - {t: 0.0, q: {slew: 0.0, lift: 0.3, tilt: -1.2, wrist_roll: 0.0, wrist_pitch: 0.0, wrist_rotate: 0.0}}
      - {t: 1.0}
      - {t: 4.0, q: {wrist_roll: 1.6755160819145563, wrist_pitch: 0.5585053606381855, wrist_rotate: 1.6755160819145563}}
      - {t: 5.0}
      - {t: 8.0, q: {wrist_roll: 0.0, wrist_pitch: 0.0, wrist_rotate: 0.0}}
plant:
  # P-IV's rig has gear backlash in the helical actuators and runs the backlash inverse on every
  # wrist joint (sec. 4.5). P-IV gives no gap: P-II's 2.7 mrad (0.15 deg) on each wrist gear.
  # Drive side (piston) 0.25 kg m^2 at the joint: lighter, its 6 kN friction band is stiffer
  # than 20 RK4 substeps resolve (0.0114 kg m^2, a 5 kg piston, chatters by 0.1-0.2 deg RMS even with
  # no gap; docs/results.md, P-IV). Mesh damping ratio 0.2 on the drive side.
  model: gear_backlash
  options: {substeps: 20}
  backlash:
    joints:
      wrist_roll: {gap: 0.0027, drive_inertia: 0.25, damping: 245.0}
      wrist_pitch: {gap: 0.0027, drive_inertia: 0.25, damping: 245.0}
      wrist_rotate: {gap: 0.0027, drive_inertia: 0.25, damping: 245.0}
controllers:
  - vdc
  - {kind: vdc, name: uncompensated, backlash_inverse: false}
  # wrist gains: the best of a sweep on this file's plant (20 l/min valves, gear gaps;
  # docs/results.md, P-IV): roll 25 (28 rings), pitch 14 (16 oscillates), rotate 40 (50: the
  # whole wrist oscillates); the arm keeps arm_tracking's
  - kind: p_baseline
    name: baseline
    gains: {slew: 5.0, lift: 10.0, tilt: 12.0, wrist_roll: 25.0, wrist_pitch: 14.0, wrist_rotate: 40.0}
metrics:
  - rmse_deg
  - valve_saturation_s
  - valve_peak
  - {ratio: rmse_deg, of: vdc, over: uncompensated}
  - {worst: ratio.vdc_over_uncompensated, joints: [wrist_roll, wrist_pitch, wrist_rotate], label: worst_wrist}
  - {ratio: rmse_deg, of: vdc, over: baseline}
  # the adapted inverse [1/m, c_r, c_l] of each wrist joint at the end (true gap: c_r = -c_l = 1.35 mrad)
  - {learned: theta_hat.backlash_wrist_roll, run: vdc, label: theta_bc_roll}
  - {learned: theta_hat.backlash_wrist_pitch, run: vdc, label: theta_bc_pitch}
  - {learned: theta_hat.backlash_wrist_rotate, run: vdc, label: theta_bc_rotate}
  - {worst: ratio.vdc_over_baseline, joints: [wrist_roll, wrist_pitch, wrist_rotate], label: worst_wrist}
acceptance:
  - ratio.vdc_over_baseline.worst_wrist < 1.0
  # P-IV: the trajectory is designed so that the controller's peak command is about 70 %
  - 0.6 <= max(vdc.valve_peak.wrist_roll_actuator, vdc.valve_peak.wrist_rotate_actuator) <= 0.8
  - vdc.valve_saturation_s.wrist_roll_actuator == 0 and vdc.valve_saturation_s.wrist_rotate_actuator == 0
  # No acceptance on the backlash inverse: over eight sensor-noise seeds its worst wrist joint
  # is 0.95-1.18x the uncompensated run's RMSE (docs/results.md, P-IV), so "compensated below
  # uncompensated" held for one seed only; the ratio stays a metric.
notes:
  - wrist peak speeds 60, 20, 60 deg/s; baseline k_p 5, 10, 12, 25, 14, 40
