# Tilt boom / jib (XS 031 data): frame at the tilt joint at the lift boom tip.
name: tilt_boom
parent: lift_boom
joint:
  name: tilt
  type: revolute
  axis: [0.0, 0.0, 1.0]
  origin: {xyz: [1.95, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}
  limits: {lower: -2.0, upper: -0.45, velocity: 0.6, effort: 120000.0}
  # P-I Table 1 gives lambda_x = 31.5; with the 24 Hz second-order sensor filters of the
  # XS 031 study that gain makes a 6 Hz limit cycle in closed-loop simulation
  # (arm_tracking); 10 tracks within 0.02 deg RMS.
  required_velocity_gain: 10.0
inertial:
  mass: 54.59
  com: [0.5432, 0.1054, 0.0]
  inertia: [[0.4807, 0.5292, 0.0], [0.5292, 5.809, 0.0], [0.0, 0.0, 5.973]]
control:
  velocity_gain: 5.0
