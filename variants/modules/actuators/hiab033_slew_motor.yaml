# Slew drive of a forestry / loader crane: a valve-controlled hydraulic motor turning a pinion
# on the slewing ring (kind hydraulic_motor). Representative figures, sized to the rack-and-pinion
# slew it replaces (same volume per joint radian, D r / eta_v = 4.7e-4 m^3/rad against the rack's
# A u_p = 4.5e-4 m^3/rad, so the same NG6 12 l/min valve): a 100 cc/rev motor, a slewing ring of
# 112 teeth on a 16-tooth pinion behind a 4:1 planetary stage (r = 7 x 4 = 28).
name: slew_actuator
kind: hydraulic_motor
joint: slew
gear_ratio: 28.0
motor:
  displacement: 1.5915e-5       # 100 cc/rev / (2 pi) [m^3/rad]
  volumetric_efficiency: 0.95   # catalogue figure at rated speed and pressure
  mechanical_efficiency: 0.90   # catalogue figure (hydro-mechanical)
  leakage: 2.0e-13              # cross-port [m^3/(s Pa)]: 0.1 l/min at 10 MPa
  chamber_volume_a: 1.0e-3      # motor half + 2 m of hose [m^3]
  chamber_volume_b: 1.0e-3
  bulk_modulus: 9.0e8
  friction:                     # at the motor shaft; x r eta_m ~ the rack's 135 N m and 16 N m s/rad at the joint
    coulomb_positive: 5.0
    coulomb_negative: 5.0
    viscous_positive: 0.02
    viscous_negative: 0.02
    smoothing_velocity: 0.15    # rad/s at the motor: the rack's 0.0005 m/s at the joint
valve: {include: ../valves/ng6_12lpm.yaml}
control:
  # The rack's P-II gains carried over through the drive. k_f: the same force-loop bandwidth
  # beta k_f as the rack's 5.4e-8 (mapping the flow per joint-torque error instead gives 1.08e-7:
  # with the motor's smaller oil volume that loop is twice as fast and, with the sensor model's
  # pressure noise and filters, drove the valve into saturation: 0.19 deg RMSE against 0.005).
  # k_x: the same flow per joint-rate error, x_a r k_x = (x_a u_p k_x)_rack / u_p.
  force_gain: 5.4e-8
  velocity_gain: 8.2e-7
