# Slew column of a Hiab 033-class loader crane, rotating about the vertical base axis.
# Mass and inertia are representative (HYDRAULIC_CRANE_PARAMETERS.md gives none for
# the column); frame at the slew joint, z up.
name: column
parent: base
joint:
  name: slew
  type: revolute
  axis: [0.0, 0.0, 1.0]
  origin: {xyz: [0.0, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}
  limits: {lower: -3.2, upper: 3.2, velocity: 0.5, effort: 60000.0}
  required_velocity_gain: 5.259        # P-II experiments
inertial:
  mass: 180.0
  com: [0.05, 0.0, 0.55]
  inertia: [[12.0, 0.0, 0.0], [0.0, 12.0, 0.0], [0.0, 0.0, 4.5]]
control:
  velocity_gain: 5.0
