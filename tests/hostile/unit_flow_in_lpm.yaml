# expect-exit: 2
# expect-message: actuators[1].valve.nominal_flow: 40 m^3/s is above the plausible 0.05 m^3/s for this machine class; reads like l/min
# args: --strict
# Unit slip: the valve's nominal flow in l/min (40 l/min written as 40 m^3/s).
name: unit_flow_in_lpm
links:
  - include: ../../variants/modules/links/hiab033_column.yaml
  - include: ../../variants/modules/links/hiab033_lift_boom.yaml
actuators:
  - include: ../../variants/modules/actuators/hiab033_slew_rack_and_pinion.yaml
  - include: ../../variants/modules/actuators/hiab033_lift_cylinder.yaml
    valve: {nominal_flow: 40.0}
