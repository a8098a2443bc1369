# Piston of a 360-degree helical-gear rotary actuator of the spherical wrist (P-IV: Eckart
# E3150-360 class). The inside is a symmetric cylinder (P-IV sec. 3.1), modelled with
# equal areas (rod 0, annulus bore 0.10 m). Stroke 0.31 m: with the gear ratio 0.0477 m/rad
# (lead 0.30 m per turn) the piston stays inside the stroke over -pi..pi. Sizes are
# representative: P-IV gives the ranges and the valve, not the actuator's internals.
bore: 0.10
rod: 0.0
stroke: 0.31
closed_length: 1.0
dead_volume_a: 1.0e-3
dead_volume_b: 1.0e-3
bulk_modulus: 9.0e8
leakage: 1.0e-16
friction:
  # Helical gears "cause significant friction" (P-IV sec. 1): 6 kN at the piston is about
  # 290 N m at the shaft, 4 % of the stall torque.
  coulomb_positive: 6000.0
  coulomb_negative: 6000.0
  viscous_positive: 8000.0
  viscous_negative: 8000.0
  smoothing_velocity: 0.0005
