# MISTAKE: the backlash inverse's bounds are inverted for c_r (lower above upper).
name: backlash_bounds_inverted
links:
  - include: ../../variants/modules/links/hiab033_column.yaml
  - include: ../../variants/modules/links/hiab033_lift_boom.yaml
actuators:
  - include: ../../variants/modules/actuators/hiab033_slew_rack_and_pinion.yaml
    backlash:
      lower: [0.9, 0.01, -0.01]
      upper: [1.1, 0.0, 0.0]
  - include: ../../variants/modules/actuators/hiab033_lift_cylinder.yaml
