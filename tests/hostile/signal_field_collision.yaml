# expect-exit: 2
# expect-message: the signals 'q.d_lift' and 'q_d.lift' would both be the C field 'q_d_lift'
# Joints lift and d_lift: the sensor q.d_lift and the reference q_d.lift map to one C name.
include: ../../variants/hiab033_arm.yaml
name: hostile_fields
links:
  - include: ../../variants/modules/links/hiab033_column.yaml
  - include: ../../variants/modules/links/hiab033_lift_boom.yaml
  - include: ../../variants/modules/links/hiab033_tilt_boom.yaml
    joint: {name: d_lift}
actuators:
  - include: ../../variants/modules/actuators/hiab033_slew_rack_and_pinion.yaml
  - include: ../../variants/modules/actuators/hiab033_lift_cylinder.yaml
  - {include: ../../variants/modules/actuators/hiab033_tilt_cylinder.yaml, joint: d_lift}
