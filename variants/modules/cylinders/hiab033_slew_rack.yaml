# Slew rack cylinder phi 80 - 607, connected symmetrically (P-II): both chambers see the
# full piston area, modelled as rod 0.
bore: 0.080
rod: 0.0
stroke: 0.607
closed_length: 1.0
dead_volume_a: 1.0e-3
dead_volume_b: 1.0e-3
bulk_modulus: 9.0e8
leakage: 1.0e-16
friction:
  coulomb_positive: 1500.0
  coulomb_negative: 1500.0
  viscous_positive: 2000.0
  viscous_negative: 2000.0
  smoothing_velocity: 0.0005
