# MISTAKE: cylinder rod (90 mm) thicker than its bore (80 mm).
name: rod_thicker_than_bore
links:
  - include: ../../variants/modules/links/hiab033_column.yaml
  - include: ../../variants/modules/links/hiab033_lift_boom.yaml
actuators:
  - include: ../../variants/modules/actuators/hiab033_slew_rack_and_pinion.yaml
  - include: ../../variants/modules/actuators/hiab033_lift_cylinder.yaml
    cylinder: {rod: 0.090}
