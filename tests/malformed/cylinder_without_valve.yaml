# MISTAKE: a cylinder actuator with no valve (the "valve" field is missing).
name: cylinder_without_valve
links:
  - include: ../../variants/modules/links/hiab033_column.yaml
  - include: ../../variants/modules/links/hiab033_lift_boom.yaml
actuators:
  - include: ../../variants/modules/actuators/hiab033_slew_rack_and_pinion.yaml
  - name: lift_cylinder
    kind: triangle_cylinder
    joint: lift
    cylinder: {include: ../../variants/modules/cylinders/hiab033_lift_tilt.yaml}
    mount: {a: 0.45, b: 1.0, phi0: 1.40}
    control: {force_gain: 3.0e-6, velocity_gain: 0.03}
