# MISTAKE: unknown key ("colour" is not a field of a link).
name: unknown_key
links:
  - include: ../../variants/modules/links/hiab033_column.yaml
    colour: red
actuators:
  - include: ../../variants/modules/actuators/hiab033_slew_rack_and_pinion.yaml
