# MISTAKE: the wrist is given two gripper objects (a variant carries one tool object).
name: wrist_two_grippers
links:
  - include: ../../variants/modules/links/hiab033_column.yaml
  - include: ../../variants/modules/links/hiab033_wrist_link3.yaml
    parent: column
actuators:
  - include: ../../variants/modules/actuators/hiab033_slew_rack_and_pinion.yaml
  - include: ../../variants/modules/actuators/hiab033_wrist_rotate_helical.yaml
tool:
  - include: ../../variants/modules/tools/hiab033_wrist_gripper.yaml
  - include: ../../variants/modules/tools/hiab033_wrist_gripper.yaml
    name: second_gripper
