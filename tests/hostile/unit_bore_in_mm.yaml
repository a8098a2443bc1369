# expect-exit: 2
# expect-message: actuators[1].cylinder.bore: at full opening the valve moves the piston (bore 80 m)
# Unit slip: the lift cylinder's bore and rod in millimetres (80/60 mm written as 80/60 m).
name: unit_bore_in_mm
links:
  - include: ../../variants/modules/links/hiab033_column.yaml
  - include: ../../variants/modules/links/hiab033_lift_boom.yaml
actuators:
  - include: ../../variants/modules/actuators/hiab033_slew_rack_and_pinion.yaml
  - include: ../../variants/modules/actuators/hiab033_lift_cylinder.yaml
    cylinder: {bore: 80.0, rod: 60.0}
