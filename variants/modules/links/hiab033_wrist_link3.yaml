# Spherical wrist, link 3 (P-IV rigid link B3): rotates the tool about its own x axis,
# which passes through the wrist centre (all three axes meet there). Range 360 deg (P-IV).
name: wrist_link3
parent: wrist_link2
joint:
  name: wrist_rotate
  type: revolute
  axis: [1.0, 0.0, 0.0]
  origin: {xyz: [0.30, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}
  limits: {lower: -3.14159, upper: 3.14159, velocity: 1.5, effort: 7000.0}
  required_velocity_gain: 10.0
inertial:
  mass: 50.0
  com: [0.08, 0.0, 0.0]
  inertia: [[0.4, 0.0, 0.0], [0.0, 0.5, 0.0], [0.0, 0.0, 0.5]]
control:
  velocity_gain: 5.0
