# MISTAKE: wrong type: a string where a number (the mass in kg) is expected.
name: wrong_type
links:
  - include: ../../variants/modules/links/hiab033_column.yaml
    inertial:
      mass: heavy
actuators:
  - include: ../../variants/modules/actuators/hiab033_slew_rack_and_pinion.yaml
