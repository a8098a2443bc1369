# P-IV Fig. 5: quintic wrist orientation moves with the arm tip held. Each wrist joint peaks at
# 60, 20, 60 deg/s (a quintic's peak speed is 1.875 x its mean: strokes of 96, 32, 96 deg in 3 s).
name: wrist_fixed_tip
description: wrist roll, pitch, rotate out and back at up to 60, 20, 60 deg/s, arm held (P-IV Fig. 5)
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
controllers:
  - vdc
  # wrist gains: the best of a sweep of k_p in {1, 2, 3, 4, 6, 8, 10, 12, 15, 20} per wrist
  # joint (pitch oscillates from 10, roll and rotate from 20); the arm keeps arm_tracking's
  - kind: p_baseline
    name: baseline
    gains: {slew: 5.0, lift: 10.0, tilt: 12.0, wrist_roll: 15.0, wrist_pitch: 8.0, wrist_rotate: 15.0}
metrics:
  - rmse_deg
  - {ratio: rmse_deg, of: vdc, over: baseline}
  - {worst: ratio.vdc_over_baseline, joints: [wrist_roll, wrist_pitch, wrist_rotate], label: worst_wrist}
acceptance:
  - ratio.vdc_over_baseline.worst_wrist < 1.0
notes:
  - wrist peak speeds 60, 20, 60 deg/s; baseline k_p 5, 10, 12, 15, 8, 15
