# MISTAKE: a floating base that does not provide its pose estimate signals.
name: floating_base_without_signals
base:
  kind: floating
  signals: [velocity, acceleration]
links:
  - include: ../../variants/modules/links/hiab033_column.yaml
  - include: ../../variants/modules/links/hiab033_lift_boom.yaml
actuators:
  - include: ../../variants/modules/actuators/hiab033_slew_rack_and_pinion.yaml
  - include: ../../variants/modules/actuators/hiab033_lift_cylinder.yaml
