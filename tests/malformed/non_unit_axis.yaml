# MISTAKE: joint axis is not a unit vector.
name: non_unit_axis
links:
  - include: ../../variants/modules/links/hiab033_column.yaml
    joint:
      axis: [0.0, 0.0, 2.0]
actuators:
  - include: ../../variants/modules/actuators/hiab033_slew_rack_and_pinion.yaml
