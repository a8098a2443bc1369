# MISTAKE: includes a part that the shipped module library does not hold.
name: unknown_library_part
links:
  - include: vdc:modules/links/hiab033_column.yaml
  - include: vdc:modules/links/hiab033_no_such_boom.yaml
actuators:
  - include: vdc:modules/actuators/hiab033_slew_rack_and_pinion.yaml
