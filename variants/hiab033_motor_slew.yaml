# The flagship arm with the slew drive of forestry and loader cranes: a hydraulic motor on a
# pinion meshing with the slewing ring (kind hydraulic_motor) instead of the rack and pinion.
# Everything else is hiab033_arm unchanged (same links, lift and tilt cylinders, valves).
name: hiab033_motor_slew
description: Hiab 033-class arm, slew by a hydraulic motor and slewing ring, lift + tilt cylinders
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
actuators:
  - include: modules/actuators/hiab033_slew_motor.yaml
  - include: modules/actuators/hiab033_lift_cylinder.yaml
  - include: modules/actuators/hiab033_tilt_cylinder.yaml
