# First passive link of the grapple (P-I open chain 6, link 61): hangs from the extension
# tip on a free revolute joint whose axis is the boom plane's normal, so it swings in the
# boom plane. l1 = 0.13 m (PAPER_RESULTS.md). Frame at the joint, -y points down the link
# when the extension is horizontal (the boom plane's up is +y of the boom frames).
name: grapple_link1
parent: extension
joint:
  name: sway_1
  type: revolute
  axis: [0.0, 0.0, 1.0]
  origin: {xyz: [1.50, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}
  limits: {lower: -3.1, upper: 3.1, velocity: 3.0, effort: 1.0}
  passive: true
  friction: 30.0           # N m s/rad (plant only): ~5 % damping of the hanging load, so a free sway
                           # decays in about 10 s, as the uncompensated runs of P-I do
inertial:
  mass: 6.0
  com: [0.0, -0.065, 0.0]
  inertia: [[0.012, 0.0, 0.0], [0.0, 0.006, 0.0], [0.0, 0.0, 0.012]]
control:
  velocity_gain: 5.0
