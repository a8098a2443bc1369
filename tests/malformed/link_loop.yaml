# MISTAKE: a loop in the graph: arm_a hangs from arm_b and arm_b from arm_a.
name: link_loop
links:
  - include: ../../variants/modules/links/hiab033_column.yaml
  - include: ../../variants/modules/links/hiab033_lift_boom.yaml
    name: arm_a
    parent: arm_b
  - include: ../../variants/modules/links/hiab033_tilt_boom.yaml
    name: arm_b
    parent: arm_a
actuators:
  - include: ../../variants/modules/actuators/hiab033_slew_rack_and_pinion.yaml
  - include: ../../variants/modules/actuators/hiab033_lift_cylinder.yaml
  - include: ../../variants/modules/actuators/hiab033_tilt_cylinder.yaml
