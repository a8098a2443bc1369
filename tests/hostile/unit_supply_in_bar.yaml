# expect-exit: 2
# expect-message: hydraulics.supply_pressure: supply_pressure (200 Pa) exceeds tank_pressure
# Unit slip: the supply pressure written in bar (200 bar = 20 MPa) instead of Pa.
name: unit_supply_in_bar
hydraulics: {supply_pressure: 200.0, tank_pressure: 0.0}
links:
  - include: ../../variants/modules/links/hiab033_column.yaml
  - include: ../../variants/modules/links/hiab033_lift_boom.yaml
actuators:
  - include: ../../variants/modules/actuators/hiab033_slew_rack_and_pinion.yaml
  - include: ../../variants/modules/actuators/hiab033_lift_cylinder.yaml
