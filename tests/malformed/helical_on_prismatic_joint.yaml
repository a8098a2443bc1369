# MISTAKE: a helical rotary actuator drives a prismatic joint.
name: helical_on_prismatic_joint
links:
  - include: ../../variants/modules/links/hiab033_column.yaml
  - include: ../../variants/modules/links/hiab033_wrist_link2.yaml
    parent: column
    joint: {type: prismatic, limits: {lower: -0.05, upper: 0.05}}
actuators:
  - include: ../../variants/modules/actuators/hiab033_slew_rack_and_pinion.yaml
  - include: ../../variants/modules/actuators/hiab033_wrist_pitch_helical.yaml
