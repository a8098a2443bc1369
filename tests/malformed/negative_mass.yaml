# MISTAKE: negative mass.
name: negative_mass
links:
  - include: ../../variants/modules/links/hiab033_column.yaml
    inertial:
      mass: -180.0
actuators:
  - include: ../../variants/modules/actuators/hiab033_slew_rack_and_pinion.yaml
