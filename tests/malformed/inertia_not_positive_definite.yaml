# MISTAKE: inertia tensor not positive definite (a negative principal moment).
name: inertia_not_pd
links:
  - include: ../../variants/modules/links/hiab033_column.yaml
    inertial:
      inertia: [[12.0, 0.0, 0.0], [0.0, 12.0, 0.0], [0.0, 0.0, -4.5]]
actuators:
  - include: ../../variants/modules/actuators/hiab033_slew_rack_and_pinion.yaml
