# MISTAKE: wrong type: a boolean where a number (the mass in kg) is expected.
name: bool_as_number
links:
  - include: ../../variants/modules/links/hiab033_column.yaml
    inertial:
      mass: true
actuators:
  - include: ../../variants/modules/actuators/hiab033_slew_rack_and_pinion.yaml
