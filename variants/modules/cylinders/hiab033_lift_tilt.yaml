# Lift / tilt cylinder phi 80/60-607 (thesis, Hiab 033); closed length, dead volume and
# leakage after the XS 031 data.
bore: 0.080
rod: 0.060
stroke: 0.607
closed_length: 0.780
dead_volume_a: 3.0e-3
dead_volume_b: 3.0e-3
bulk_modulus: 9.0e8
leakage: 1.0e-16
friction:
  coulomb_positive: 4000.0
  coulomb_negative: 4000.0
  viscous_positive: 3000.0
  viscous_negative: 3000.0
  smoothing_velocity: 0.0005
