# MISTAKE: YAML syntax error: a second ": " inside the unquoted description value.
name: syntax_error
description: slew only: one joint
links:
  - include: ../../variants/modules/links/hiab033_column.yaml
actuators:
  - include: ../../variants/modules/actuators/hiab033_slew_rack_and_pinion.yaml
