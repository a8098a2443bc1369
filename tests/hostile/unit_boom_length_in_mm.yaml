# expect-exit: 2
# expect-message: links[1].joint.origin.xyz: its length 1323.82 m is above the plausible 50 m for this machine class; reads like millimetres
# args: --strict
# Unit slip: the lift joint's placement on the column in millimetres.
name: unit_boom_length_in_mm
links:
  - include: ../../variants/modules/links/hiab033_column.yaml
  - include: ../../variants/modules/links/hiab033_lift_boom.yaml
    joint: {origin: {xyz: [250.0, 0.0, 1300.0]}}
actuators:
  - include: ../../variants/modules/actuators/hiab033_slew_rack_and_pinion.yaml
  - include: ../../variants/modules/actuators/hiab033_lift_cylinder.yaml
