# MISTAKE: an included file (parts/actuator_missing_valve_file.yaml) itself includes a
# file that does not exist; the error must point into the included file.
name: missing_nested_include
links:
  - include: ../../variants/modules/links/hiab033_column.yaml
actuators:
  - include: parts/actuator_missing_valve_file.yaml
