# expect-exit: 2
# expect-message: actuators[0].name: 'w' is reserved: the controller state struct has its own member 'w'
name: hostile_member
links:
  - include: ../../variants/modules/links/hiab033_column.yaml
actuators:
  - {include: ../../variants/modules/actuators/hiab033_slew_rack_and_pinion.yaml, name: w}
