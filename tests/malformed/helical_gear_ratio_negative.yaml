# MISTAKE: the helical actuator's gear ratio is negative.
name: helical_gear_ratio_negative
links:
  - include: ../../variants/modules/links/hiab033_column.yaml
  - include: ../../variants/modules/links/hiab033_wrist_link1.yaml
    parent: column
actuators:
  - include: ../../variants/modules/actuators/hiab033_slew_rack_and_pinion.yaml
  - include: ../../variants/modules/actuators/hiab033_wrist_roll_helical.yaml
    gear_ratio: -0.0477
