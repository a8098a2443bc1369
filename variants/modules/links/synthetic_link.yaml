# A generic 0.5 m link for the synthetic scaling chains (variants/synthetic/): joint about
# its z axis at the end of the previous link; name, parent and joint name are overridden.
name: link
parent: base
joint:
  name: joint
  type: revolute
  axis: [0.0, 0.0, 1.0]
  origin: {xyz: [0.5, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}
  limits: {lower: -0.5, upper: 1.05, velocity: 0.6, effort: 200000.0}
  required_velocity_gain: 10.0
inertial:
  mass: 20.0
  com: [0.25, 0.0, 0.0]
  inertia: [[0.1, 0.0, 0.0], [0.0, 0.5, 0.0], [0.0, 0.0, 0.5]]
control:
  velocity_gain: 5.0
