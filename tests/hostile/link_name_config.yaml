# expect-exit: 2
# expect-message: links[0].name: 'config' is reserved
# A link named config would write <variant>_config.h over the numeric-type header.
name: hostile_config
links:
  - {include: ../../variants/modules/links/hiab033_column.yaml, name: config}
actuators:
  - include: ../../variants/modules/actuators/hiab033_slew_rack_and_pinion.yaml
