# expect-exit: 2
# expect-message: links[0].name: 'references' is the name of the generated reference-law subsystem
# Used to end in a StopIteration traceback.
name: hostile_references
links:
  - {include: ../../variants/modules/links/hiab033_column.yaml, name: references}
actuators:
  - include: ../../variants/modules/actuators/hiab033_slew_rack_and_pinion.yaml
