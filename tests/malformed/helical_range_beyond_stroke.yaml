# MISTAKE: the helical actuator's gear ratio is too large for its 180-degree piston stroke.
name: helical_range_beyond_stroke
links:
  - include: ../../variants/modules/links/hiab033_column.yaml
  - include: ../../variants/modules/links/hiab033_wrist_link2.yaml
    parent: column
actuators:
  - include: ../../variants/modules/actuators/hiab033_slew_rack_and_pinion.yaml
  - include: ../../variants/modules/actuators/hiab033_wrist_pitch_helical.yaml
    gear_ratio: 0.09
