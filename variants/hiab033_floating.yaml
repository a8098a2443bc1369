# The flagship arm on a 6-DOF moving platform (thesis section 3.2.1, P-III): platform
# velocity, acceleration and pose come in as IMU estimates; V_r = V at the base cut; the
# tool-centre point (tilt boom tip) follows references in the inertial frame with the
# joint required velocity of thesis eq. (3.4). The arm's modules are included unchanged.
name: hiab033_floating
description: Hiab 033-class arm on a floating base, inertial TCP control
base: {kind: floating, name: base, gravity: [0.0, 0.0, -9.81], signals: [velocity, acceleration, pose]}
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
actuators:
  - include: modules/actuators/hiab033_slew_rack_and_pinion.yaml
  - include: modules/actuators/hiab033_lift_cylinder.yaml
  - include: modules/actuators/hiab033_tilt_cylinder.yaml
reference:
  kind: cartesian_tcp
  tcp_link: tilt_boom
  tcp_offset: [1.60, 0.0, 0.0]
  gain: 6.0                 # Cartesian lambda of the XS 031 study
