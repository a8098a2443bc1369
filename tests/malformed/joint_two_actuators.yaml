# MISTAKE: a joint with two actuators (both drive the slew joint).
name: joint_two_actuators
links:
  - include: ../../variants/modules/links/hiab033_column.yaml
actuators:
  - include: ../../variants/modules/actuators/hiab033_slew_rack_and_pinion.yaml
  - include: ../../variants/modules/actuators/hiab033_slew_rack_and_pinion.yaml
    name: second_slew_actuator
    joint: slew
