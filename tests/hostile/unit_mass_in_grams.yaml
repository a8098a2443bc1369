# expect-exit: 2
# expect-message: links[1].inertial.mass: 307300 kg is above the plausible 50000 kg for this machine class; reads like grams
# args: --strict
# Unit slip: the lift boom's mass in grams (307.3 kg written as 307300).
name: unit_mass_in_grams
links:
  - include: ../../variants/modules/links/hiab033_column.yaml
  - include: ../../variants/modules/links/hiab033_lift_boom.yaml
    inertial: {mass: 307300.0}
actuators:
  - include: ../../variants/modules/actuators/hiab033_slew_rack_and_pinion.yaml
  - include: ../../variants/modules/actuators/hiab033_lift_cylinder.yaml
