# The 200 kg load of the 1-DOF HSEA rig (P-V Table 1, P-VI section VI) on a horizontal
# prismatic rail: P-V section 2 studies "a linear test case. Therefore, gravitational force
# does not affect the spring compression", so the joint axis is horizontal (x, z up).
# Coordinate = load position x_l (the load sensor spans 0.54 m; our rail 0-0.38 m so that
# the piston stays inside its 0.40 m stroke). Inertia of a 0.4 x 0.3 x 0.3 m block.
name: load
parent: base
joint:
  name: load
  type: prismatic
  axis: [1.0, 0.0, 0.0]
  limits: {lower: 0.0, upper: 0.38, velocity: 0.5, effort: 20000.0}
inertial:
  mass: 200.0
  com: [0.0, 0.0, 0.0]
  inertia: [[3.0, 0.0, 0.0], [0.0, 4.17, 0.0], [0.0, 0.0, 4.17]]
control:
  velocity_gain: 12000.0    # K_O of the load object (P-VI eq. 24): the largest of a sweep that is
                            # stable without impedance (2e4 limit-cycles); see README, HSEA
