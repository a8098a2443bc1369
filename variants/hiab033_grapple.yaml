# The telescopic arm with a grapple (P-I): two passive revolute joints (l1 = 0.13 m,
# l2 = 0.21 m) carrying a 90 kg gripper with a 150 kg payload. The TCP is the centre of
# mass of gripper + payload; the anti-sway law of P-I eq. 30 (lambda = 13) acts on the
# arm's required velocities. The arm's and the telescope's modules are included unchanged.
name: hiab033_grapple
description: Hiab 033-class arm with telescope and a passive 2-DOF grapple, anti-sway TCP control
base: {include: modules/base/fixed_z_up.yaml}
hydraulics:
  supply_pressure: 20.0e6
  tank_pressure: 0.0
control:
  rate_hz: 1000.0
  force_derivative_filter_hz: 8.0
links:
  - include: modules/links/hiab033_column.yaml
  - include: modules/links/hiab033_lift_boom.yaml
  - include: modules/links/hiab033_tilt_boom.yaml
  - include: modules/links/hiab033_extension.yaml
  # Pin friction (plant only; P-I's controller assumes none, Assumption 1, and P-I reports
  # no value): calibrated so that P-I's baseline, the tuned P tip controller, settles in about
  # P-I's 7.5 s on the 1.8 s move (P-I Fig. 4). The best-tuned baseline over a friction
  # sweep settles in 9.5 s at 30 N m s/rad, 8.8 s at 40, 7.0 s at 50, 5.9 s at 90 (docs/results.md,
  # `python benchmarks/p1_antisway.py`); at 50 the 1.6 s move settles later, 9.4 s (P-I: 10.5 s).
  # sway_2 is not excited by the vertical-plane move (as in P-I): its value is not calibrated.
  - include: modules/links/hiab033_grapple_link1.yaml
    joint: {friction: 50.0}   # N m s/rad
  - include: modules/links/hiab033_grapple_link2.yaml
    joint: {friction: 50.0}   # N m s/rad
actuators:
  - include: modules/actuators/hiab033_slew_rack_and_pinion.yaml
  - include: modules/actuators/hiab033_lift_cylinder.yaml
  - include: modules/actuators/hiab033_tilt_cylinder.yaml
  - include: modules/actuators/hiab033_extension_cylinder.yaml
tool: {include: modules/tools/hiab033_gripper.yaml}
reference:
  kind: cartesian_tcp
  tcp_link: gripper
  tcp_offset: [0.0, -0.4125, 0.0]   # centre of mass of gripper (90 kg at -0.35) + payload (150 kg at -0.45)
  # Gains from a linear model of the swinging load (pendulum 0.75 m, 0.57 Hz) hung from a
  # tip that follows its required velocity with a 0.15 s lag: tip velocity
  # xdot_d + gain (x_d - x_tip) + (sway_gain - gain) s, s the load's horizontal offset.
  # A grid over gain in {1, 1.5, 2, 3, 4, 6} and sway_gain - gain in 1..29 gives the best
  # worst-case damping ratio, 0.43, at gain 2, sway_gain 4; with the arm's gain 6 no
  # sway gain damps the sway better than 0.12 (P-I's lambda = 13 acts through the passive
  # links' own required velocities, where our proof cannot take it; see rigid_link.py).
  gain: 2.0
  sway_gain: 4.0
  weights: {slew: 1.0, lift: 2.0, tilt: 1.0, telescope: 4.0}
