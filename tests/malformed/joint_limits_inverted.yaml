# MISTAKE: joint limits inverted (lower above upper).
name: joint_limits_inverted
links:
  - include: ../../variants/modules/links/hiab033_column.yaml
    joint:
      limits: {lower: 3.2, upper: -3.2}
actuators:
  - include: ../../variants/modules/actuators/hiab033_slew_rack_and_pinion.yaml
