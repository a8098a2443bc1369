# P-IV Fig. 6: quintic wrist moves at up to 40, 20, 30 deg/s while the arm moves as in
# arm_tracking (slew 0 -> 0.4, lift 0.3 -> 0.7, tilt -1.2 -> -0.7 rad and back).
name: wrist_moving_tip
description: wrist out and back at up to 40, 20, 30 deg/s while the arm moves (P-IV Fig. 6)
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
controllers:
  - vdc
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
  - wrist peak speeds 40, 20, 30 deg/s; baseline k_p 5, 10, 12, 15, 8, 15
