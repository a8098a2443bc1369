# Extension cylinder phi 45/30-1350 (thesis, Hiab 033); dead volume after the XS 031 data.
bore: 0.045
rod: 0.030
stroke: 1.35
closed_length: 1.6
dead_volume_a: 5.0e-3
dead_volume_b: 5.0e-3
bulk_modulus: 9.0e8
leakage: 1.0e-16
friction:
  coulomb_positive: 1500.0
  coulomb_negative: 1500.0
  viscous_positive: 2000.0
  viscous_negative: 2000.0
  smoothing_velocity: 0.0005
