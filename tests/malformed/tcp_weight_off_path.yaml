# MISTAKE: a TCP weight for a joint that is not between the base and the TCP.
name: tcp_weight_off_path
links:
  - include: ../../variants/modules/links/hiab033_column.yaml
  - include: ../../variants/modules/links/hiab033_lift_boom.yaml
  - include: ../../variants/modules/links/hiab033_tilt_boom.yaml
actuators:
  - include: ../../variants/modules/actuators/hiab033_slew_rack_and_pinion.yaml
  - include: ../../variants/modules/actuators/hiab033_lift_cylinder.yaml
  - include: ../../variants/modules/actuators/hiab033_tilt_cylinder.yaml
reference:
  kind: cartesian_tcp
  tcp_link: tilt_boom
  weights: {slew: 1.0, telescope: 2.0}
