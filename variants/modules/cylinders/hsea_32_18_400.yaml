# HSEA cylinder phi 32/18-400 (P-V Table 1, P-VI section VI), bulk modulus 900 MPa,
# leakage C_v = 1.16e-12 m^5/(N s) (P-V Table 1). Dead volumes (hoses, not given in the
# source) and the small cylinder's friction are our estimates.
bore: 0.032
rod: 0.018
stroke: 0.40
closed_length: 0.60
dead_volume_a: 2.0e-5
dead_volume_b: 2.0e-5
bulk_modulus: 9.0e8
leakage: 1.16e-12
friction:
  coulomb_positive: 100.0
  coulomb_negative: 100.0
  viscous_positive: 500.0
  viscous_negative: 500.0
  smoothing_velocity: 0.0005
