# MISTAKE: the Cartesian reference names a TCP link that does not exist.
name: tcp_link_unknown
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
  tcp_link: jib
