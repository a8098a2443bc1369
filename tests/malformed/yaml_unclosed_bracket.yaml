# MISTAKE: YAML syntax error: the flow sequence of the centre of mass is never closed.
name: unclosed_bracket
links:
  - include: ../../variants/modules/links/hiab033_column.yaml
    inertial:
      com: [0.05, 0.0, 0.55
actuators:
  - include: ../../variants/modules/actuators/hiab033_slew_rack_and_pinion.yaml
