# MISTAKE: controller 'linear' (the P-V design) on an arm without a series elastic actuator.
name: linear_controller_without_hsea
links:
  - include: ../../variants/modules/links/hiab033_column.yaml
actuators:
  - include: ../../variants/modules/actuators/hiab033_slew_rack_and_pinion.yaml
controller: linear
