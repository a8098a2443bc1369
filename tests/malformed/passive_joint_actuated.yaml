# MISTAKE: an actuator drives a joint that is declared passive.
name: passive_joint_actuated
links:
  - include: ../../variants/modules/links/hiab033_column.yaml
    joint: {passive: true}
actuators:
  - include: ../../variants/modules/actuators/hiab033_slew_rack_and_pinion.yaml
