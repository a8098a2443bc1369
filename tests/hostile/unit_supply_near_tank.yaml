# expect-exit: 2
# expect-message: hydraulics.supply_pressure: supply_pressure (2.5e+06 Pa) exceeds tank_pressure (600000 Pa) by 1.9e+06 Pa
# A 2.5 MPa supply over a 0.6 MPa tank: no room for the certified chamber pressures.
name: unit_supply_near_tank
hydraulics: {supply_pressure: 2.5e6, tank_pressure: 0.6e6}
links:
  - include: ../../variants/modules/links/hiab033_column.yaml
  - include: ../../variants/modules/links/hiab033_lift_boom.yaml
actuators:
  - include: ../../variants/modules/actuators/hiab033_slew_rack_and_pinion.yaml
  - include: ../../variants/modules/actuators/hiab033_lift_cylinder.yaml
