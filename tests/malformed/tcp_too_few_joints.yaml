# MISTAKE: a 3-D TCP position commanded through only two joints.
name: tcp_too_few_joints
links:
  - include: ../../variants/modules/links/hiab033_column.yaml
  - include: ../../variants/modules/links/hiab033_lift_boom.yaml
actuators:
  - include: ../../variants/modules/actuators/hiab033_slew_rack_and_pinion.yaml
  - include: ../../variants/modules/actuators/hiab033_lift_cylinder.yaml
reference:
  kind: cartesian_tcp
  tcp_link: lift_boom
