# The flagship arm plus its telescopic extension, redundant for the tool-centre point:
# Cartesian TCP control with the weighted pseudo-inverse of P-I eqs. 27-29. The arm's
# modules are included unchanged (their kernels are byte-identical to hiab033_arm's).
name: hiab033_telescope
description: Hiab 033-class arm with telescopic extension, Cartesian TCP control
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
actuators:
  - include: modules/actuators/hiab033_slew_rack_and_pinion.yaml
  - include: modules/actuators/hiab033_lift_cylinder.yaml
  - include: modules/actuators/hiab033_tilt_cylinder.yaml
  - include: modules/actuators/hiab033_extension_cylinder.yaml
reference:
  kind: cartesian_tcp
  tcp_link: extension
  tcp_offset: [1.50, 0.0, 0.0]
  gain: 6.0                 # Cartesian lambda of the XS 031 study
  weights: {slew: 1.0, lift: 2.0, tilt: 1.0, telescope: 4.0}
