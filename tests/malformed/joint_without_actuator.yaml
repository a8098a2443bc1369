# MISTAKE: an active (non-passive) joint with no actuator: nothing drives "lift".
name: joint_without_actuator
links:
  - include: ../../variants/modules/links/hiab033_column.yaml
  - include: ../../variants/modules/links/hiab033_lift_boom.yaml
actuators:
  - include: ../../variants/modules/actuators/hiab033_slew_rack_and_pinion.yaml
