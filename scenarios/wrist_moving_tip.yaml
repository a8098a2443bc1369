# P-IV Fig. 6: quintic wrist moves at up to 40, 20, 30 deg/s while the arm moves as in
# arm_tracking (slew 0 -> 0.4, lift 0.3 -> 0.7, tilt -1.2 -> -0.7 rad and back).
name: wrist_moving_tip
description: wrist out and back at up to 40, 20, 30 deg/s while the arm moves, wrist gear gaps (P-IV Fig. 6)
duration_s: 9.0
references:
  joint_waypoints:
    interpolation: quintic
    points:
      - {t: 0.0, q: {slew: 0.0, lift: 0.3, tilt: -1.2, wrist_roll: 0.0, wrist_pitch: 0.0, wrist_rotate: 0.0}}
      - {t: 1.0}
      - t: 4.0
        q: {slew: 0.4, lift: 0.7, tilt: -0.7, wrist_roll: 1.117010721276371, wrist_pitch: 0.5585053606381855,
            wrist_rotate: 0.8377580409572781}
      - {t: 5.0}
      - {t: 8.0, q: {slew: 0.0, lift: 0.3, tilt: -1.2, wrist_roll: 0.0, wrist_pitch: 0.0, wrist_rotate: 0.0}}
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
  - kind: p_baseline
    name: baseline
    # wrist_fixed_tip's gains (25, 14, 40) ring here while the arm moves (RMSE 1.87 / 1.58 / 0.98
    # deg); 15 / 8 / 15 track better on every wrist joint (0.96 / 1.02 / 0.72): the harder baseline
    gains: {slew: 5.0, lift: 10.0, tilt: 12.0, wrist_roll: 15.0, wrist_pitch: 8.0, wrist_rotate: 15.0}
metrics:
  - rmse_deg
  - valve_saturation_s
  - valve_peak
  - {ratio: rmse_deg, of: vdc, over: uncompensated}
  - {worst: ratio.vdc_over_uncompensated, joints: [wrist_roll, wrist_pitch, wrist_rotate], label: worst_wrist}
  - {ratio: rmse_deg, of: vdc, over: baseline}
  - {worst: ratio.vdc_over_baseline, joints: [wrist_roll, wrist_pitch, wrist_rotate], label: worst_wrist}
acceptance:
  - ratio.vdc_over_baseline.worst_wrist < 1.0
  # slower wrist moves than Fig. 5 (40, 20, 30 deg/s): the same valves peak lower, never saturate
  - vdc.valve_saturation_s.wrist_roll_actuator == 0 and vdc.valve_saturation_s.wrist_rotate_actuator == 0
  # No acceptance on the backlash inverse: over eight sensor-noise seeds its worst wrist joint
  # is 0.95-1.18x the uncompensated run's RMSE (docs/results.md, P-IV), so "compensated below
  # uncompensated" held for one seed only; the ratio stays a metric.
notes:
  - wrist peak speeds 40, 20, 30 deg/s; baseline k_p 5, 10, 12, 15, 8, 15
