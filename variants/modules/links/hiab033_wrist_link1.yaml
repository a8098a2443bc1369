# Spherical wrist, link 1 (P-IV rigid link B1): the first helical actuator's housing and
# bracket, rolling about the tilt boom's axis (x) at the boom tip. Range 360 deg (P-IV).
# The three wrist links weigh 200 kg together (P-IV sec. 6); the split 80 / 70 / 50 kg and
# the inertias are representative.
name: wrist_link1
parent: tilt_boom
joint:
  name: wrist_roll
  type: revolute
  axis: [1.0, 0.0, 0.0]
  origin: {xyz: [1.50, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}
  limits: {lower: -3.14159, upper: 3.14159, velocity: 1.5, effort: 7000.0}
  required_velocity_gain: 10.0
inertial:
  mass: 80.0
  com: [0.12, 0.0, 0.0]
  inertia: [[0.8, 0.0, 0.0], [0.0, 1.2, 0.0], [0.0, 0.0, 1.2]]
control:
  velocity_gain: 5.0
