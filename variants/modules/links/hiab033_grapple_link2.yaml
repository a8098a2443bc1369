# Second passive link of the grapple (P-I link 63, the rotator housing): a free revolute
# joint about the first link's x axis, so it swings across the boom plane. l2 = 0.21 m.
name: grapple_link2
parent: grapple_link1
joint:
  name: sway_2
  type: revolute
  axis: [1.0, 0.0, 0.0]
  origin: {xyz: [0.0, -0.13, 0.0], rpy: [0.0, 0.0, 0.0]}
  limits: {lower: -1.5, upper: 1.5, velocity: 3.0, effort: 1.0}
  passive: true
  friction: 30.0           # N m s/rad (plant only), see grapple_link1
inertial:
  mass: 15.0
  com: [0.0, -0.105, 0.0]
  inertia: [[0.08, 0.0, 0.0], [0.0, 0.05, 0.0], [0.0, 0.0, 0.08]]
control:
  velocity_gain: 5.0
