# Telescopic extension (XS 031 data, HYDRAULIC_CRANE_PARAMETERS.md): prismatic joint along
# the tilt boom's x axis, frame at the extension's root, coordinate = piston position.
name: extension
parent: tilt_boom
joint:
  name: telescope
  type: prismatic
  axis: [1.0, 0.0, 0.0]
  origin: {xyz: [1.20, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}
  limits: {lower: 0.05, upper: 1.30, velocity: 0.4, effort: 60000.0}
  required_velocity_gain: 10.0
inertial:
  mass: 9.26
  com: [0.6219, 0.0, 0.0]
  inertia: [[0.00663, 0.0, 0.0], [0.0, 1.484, 0.0], [0.0, 0.0, 1.484]]
control:
  velocity_gain: 5.0
