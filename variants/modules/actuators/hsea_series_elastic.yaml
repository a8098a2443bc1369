# Hydraulic series elastic actuator (P-V, P-VI): phi 32/18-400 cylinder, 2 kg piston, spring
# 1000 N/mm inside the pretension zone and 500 N/mm beyond (P-VI section VI, Fig. 3), NG6
# 40 l/min servo valve (Kq = 6.7e-4 m^2/s of P-V Table 1 is this valve's flow at full
# command), impedance gains of P-VI eq. 37 (D_x, D_d swapped back, see the schema).
name: hsea
kind: series_elastic_cylinder
joint: load
offset: 0.01
piston_mass: 2.0
cylinder: {include: ../cylinders/hsea_32_18_400.yaml}
valve: {include: ../valves/ng6_40lpm.yaml}
spring:
  k_inner: 1.0e6
  k_outer: 5.0e5
  pretension: 0.005         # not printed in P-V/P-VI; our choice within the 15 mm sensor range
  switch_width: 2.0e-4
  range: 0.015
control:
  force_gain: 5.0e-8
  velocity_gain: 5.0e-4     # k_x; 2e-3 limit-cycles with K_O = 12000 (sweep on the plant)
  spring_gain: 30.0
  piston_velocity_gain: 200.0
impedance:
  stiffness_gain: 1.75      # D_x [1/s]  (P-VI prints 5e-5: swapped, see the schema)
  force_gain: 5.0e-5        # D_d [m/(N s)]  (P-VI prints 1.75)
  desired_force: 0.0        # f_d = 0 (P-VI eq. 35)
environment: passive_contact
