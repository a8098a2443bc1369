# Spherical wrist, link 2 (P-IV rigid link B2): pitches about its z axis, which meets the
# roll axis 0.25 m from the boom tip (the wrist centre). Range 180 deg (P-IV).
name: wrist_link2
parent: wrist_link1
joint:
  name: wrist_pitch
  type: revolute
  axis: [0.0, 0.0, 1.0]
  origin: {xyz: [0.25, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}
  limits: {lower: -1.5708, upper: 1.5708, velocity: 1.5, effort: 7000.0}
  required_velocity_gain: 10.0
inertial:
  mass: 70.0
  com: [0.15, 0.0, 0.0]
  inertia: [[0.6, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
control:
  velocity_gain: 5.0
