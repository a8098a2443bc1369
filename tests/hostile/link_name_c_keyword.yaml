# expect-exit: 2
# expect-message: links[0].name: 'int' is a C keyword
# A link named int becomes the struct member p->int, which gcc refuses.
name: hostile_keyword
links:
  - {include: ../../variants/modules/links/hiab033_column.yaml, name: int}
actuators:
  - include: ../../variants/modules/actuators/hiab033_slew_rack_and_pinion.yaml
