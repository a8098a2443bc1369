# MISTAKE: duplicate key (mass is given twice in the same mapping).
name: duplicate_key
links:
  - include: ../../variants/modules/links/hiab033_column.yaml
    inertial:
      mass: 180.0
      com: [0.05, 0.0, 0.55]
      mass: 18.0
actuators:
  - include: ../../variants/modules/actuators/hiab033_slew_rack_and_pinion.yaml
