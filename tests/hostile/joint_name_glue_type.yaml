# expect-exit: 2
# expect-message: links[0].joint.name: the generated C name 'hostile_joint_references_t' would be defined twice
# The reference kernel of joint t is <variant>_references_t, the glue's references struct.
name: hostile_joint
links:
  - include: ../../variants/modules/links/hiab033_column.yaml
    joint: {name: t}
actuators:
  - {include: ../../variants/modules/actuators/hiab033_slew_rack_and_pinion.yaml, joint: t}
