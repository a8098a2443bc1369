# Tilt boom / jib (XS 031 data): frame at the tilt joint at the lift boom tip.
name: tilt_boom
parent: lift_boom
joint:
  name: tilt
  type: revolute
  axis: [0.0, 0.0, 1.0]
  origin: {xyz: [1.95, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}
  limits: {lower: -2.0, upper: -0.45, velocity: 0.6, effort: 120000.0}
  required_velocity_gain: 31.5         # P-I Table 1 (lambda_x2)
inertial:
  mass: 54.59
  com: [0.5432, 0.1054, 0.0]
  inertia: [[0.4807, 0.5292, 0.0], [0.5292, 5.809, 0.0], [0.0, 0.0, 5.973]]
control:
  velocity_gain: 5.0
