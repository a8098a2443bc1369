# expect-exit: 2
# expect-message: links[1].joint.limits.lower: |lower| = 30 rad is above the plausible 6.28319 rad for this machine class; reads like degrees
# args: --strict
# Unit slip: the lift joint's limits in degrees.
name: unit_limits_in_degrees
links:
  - include: ../../variants/modules/links/hiab033_column.yaml
  - include: ../../variants/modules/links/hiab033_lift_boom.yaml
    joint: {limits: {lower: -30.0, upper: 60.0}}
actuators:
  - include: ../../variants/modules/actuators/hiab033_slew_rack_and_pinion.yaml
  - include: ../../variants/modules/actuators/hiab033_lift_cylinder.yaml
