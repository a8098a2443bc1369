# The flagship arm with a 3-DOF hydraulic spherical wrist (P-IV): three helical-gear rotary
# actuators (360 / 180 / 360 deg) roll, pitch and rotate a 90 kg gripper at the tilt boom's
# tip; 6-DOF in all. The arm's modules are included unchanged (P-IV's arm has slew, lift and
# tilt, no extension). As in P-IV, every joint follows its own reference: the wrist's
# orientation references are wrist-joint angles (P-IV Fig. 4, eqs. 30-32 / 62-64) and the
# tip position is held by the arm's joint references. Every wrist joint has P-IV's adaptive
# backlash inverse (sec. 4.5, eqs. 62-64); the wrist valves are sized so that the wrist's
# peak command is about 70 % on P-IV's moves, as P-IV's (docs/results.md, P-IV).
name: hiab033_wrist
description: Hiab 033-class arm with a 3-DOF helical-actuator spherical wrist and a gripper (P-IV)
base: {include: modules/base/fixed_z_up.yaml}
hydraulics:
  supply_pressure: 20.0e6
  tank_pressure: 0.0
control:
  rate_hz: 1000.0
  force_derivative_filter_hz: 8.0
links:
  - include: modules/links/hiab033_column.yaml
  - include: modules/links/hiab033_lift_boom.yaml
  - include: modules/links/hiab033_tilt_boom.yaml
  - include: modules/links/hiab033_wrist_link1.yaml
  - include: modules/links/hiab033_wrist_link2.yaml
  - include: modules/links/hiab033_wrist_link3.yaml
actuators:
  - include: modules/actuators/hiab033_slew_rack_and_pinion.yaml
  - include: modules/actuators/hiab033_lift_cylinder.yaml
  - include: modules/actuators/hiab033_tilt_cylinder.yaml
  - include: modules/actuators/hiab033_wrist_roll_helical.yaml
    valve: {include: modules/valves/ng6_20lpm.yaml}   # peak command about 70 % on P-IV's moves
    backlash: &wrist_backlash
      # The adaptive backlash inverse of P-IV sec. 4.5 (eqs. 58-64, P-II's), as hiab033_backlash:
      # theta_bc = [1/m, c_r, c_l] adapted from [1, 0, 0] with projection, c_k = 0.0005 rad/s.
      inverse_slope: 1.0
      right_offset: 0.0
      left_offset: 0.0
      lower: [0.9, 0.0, -0.01]
      upper: [1.1, 0.01, 0.0]
      jump_gain: 0.0005
      adaptation: {enabled: true, rate: 1.0e-2}
  - include: modules/actuators/hiab033_wrist_pitch_helical.yaml
    valve: {include: modules/valves/ng6_20lpm.yaml}   # peak command about 70 % on P-IV's moves
    backlash: *wrist_backlash
  - include: modules/actuators/hiab033_wrist_rotate_helical.yaml
    valve: {include: modules/valves/ng6_20lpm.yaml}   # peak command about 70 % on P-IV's moves
    backlash: *wrist_backlash
tool: {include: modules/tools/hiab033_wrist_gripper.yaml}
reference: {kind: joint_space}
