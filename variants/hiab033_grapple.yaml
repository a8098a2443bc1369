# The telescopic arm with a grapple (P-I): two passive revolute joints (l1 = 0.13 m,
# l2 = 0.21 m) carrying a 90 kg gripper with a 150 kg payload. The TCP is the centre of
# mass of gripper + payload; the anti-sway law of P-I eq. 30 (lambda = 13) acts on the
# arm's required velocities. The arm's and the telescope's modules are included unchanged.
name: hiab033_grapple
description: Hiab 033-class arm with telescope and a passive 2-DOF grapple, anti-sway TCP control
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
  - include: modules/links/hiab033_extension.yaml
  - include: modules/links/hiab033_grapple_link1.yaml
  - include: modules/links/hiab033_grapple_link2.yaml
actuators:
  - include: modules/actuators/hiab033_slew_rack_and_pinion.yaml
  - include: modules/actuators/hiab033_lift_cylinder.yaml
  - include: modules/actuators/hiab033_tilt_cylinder.yaml
  - include: modules/actuators/hiab033_extension_cylinder.yaml
tool: {include: modules/tools/hiab033_gripper.yaml}
reference:
  kind: cartesian_tcp
  tcp_link: gripper
  tcp_offset: [0.0, -0.4125, 0.0]   # centre of mass of gripper (90 kg at -0.35) + payload (150 kg at -0.45)
  gain: 6.0
  sway_gain: 13.0                   # P-I: lambda_61 = lambda_63 = 13
  weights: {slew: 1.0, lift: 2.0, tilt: 1.0, telescope: 4.0}
