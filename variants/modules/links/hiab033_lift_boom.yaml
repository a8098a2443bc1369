# Lift boom (XS 031 data, HYDRAULIC_CRANE_PARAMETERS.md): frame at the lift joint on top of
# the column, x along the boom, z the horizontal joint axis.
name: lift_boom
parent: column
joint:
  name: lift
  type: revolute
  axis: [0.0, 0.0, 1.0]
  origin: {xyz: [0.25, 0.0, 1.30], rpy: [1.5707963267948966, 0.0, 0.0]}
  limits: {lower: -0.5, upper: 1.05, velocity: 0.6, effort: 200000.0}
  # P-I Table 1 gives lambda_x = 27.49; with the 24 Hz second-order sensor filters of the
  # XS 031 study that gain makes a 6 Hz limit cycle in closed-loop simulation
  # (arm_tracking); 10 tracks within 0.02 deg RMS.
  required_velocity_gain: 10.0
inertial:
  mass: 307.30
  com: [0.1418, 0.1656, 0.0]
  inertia: [[5.892, 5.476, 0.0], [5.476, 28.67, 0.0], [0.0, 0.0, 29.79]]
control:
  velocity_gain: 5.0
