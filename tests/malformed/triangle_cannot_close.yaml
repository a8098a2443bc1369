# MISTAKE: triangle mount that cannot reach the cylinder's length: with a = 0.45 m and
# b = 0.30 m the pin distance is at most 0.75 m, shorter than the 0.78 m closed length.
name: triangle_cannot_close
links:
  - include: ../../variants/modules/links/hiab033_column.yaml
  - include: ../../variants/modules/links/hiab033_lift_boom.yaml
actuators:
  - include: ../../variants/modules/actuators/hiab033_slew_rack_and_pinion.yaml
  - include: ../../variants/modules/actuators/hiab033_lift_cylinder.yaml
    mount: {a: 0.45, b: 0.30, phi0: 1.40}
