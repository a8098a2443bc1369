# The flagship arm whose slew rack-and-pinion gets the adaptive backlash inverse of P-II
# section 5 (smooth switches, theta_bc = [1/m, c_r, c_l] adapted from [1, 0, 0] with
# projection, required velocity of P-II eq. 62). Everything else is the arm unchanged.
name: hiab033_backlash
description: Hiab 033-class arm whose rack-and-pinion slew has an adaptive backlash inverse (P-II)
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
actuators:
  - include: modules/actuators/hiab033_slew_rack_and_pinion.yaml
    backlash:
      inverse_slope: 1.0        # P-II: adaptation starts from [1, 0, 0]
      right_offset: 0.0
      left_offset: 0.0
      lower: [0.9, 0.0, -0.01]
      upper: [1.1, 0.01, 0.0]
      # c_k, the boundary gain of the jump (P-II eq. 60; the paper gives no value). The
      # schema default 0.05 rad/s adds about c_k sign(qdot_d) to the required velocity as long
      # as the gap estimate c_r - c_l is below 1/c_s = 1 mrad (eq. 61), i.e. from the start
      # at [1, 0, 0]: in simulation the slew then ran 0.5 deg ahead during every ramp.
      # Sweep (vdc-compose simulate, one backlash_3s cycle, true gap 2.7 mrad, sim/gear_backlash.py):
      #   c_k [rad/s]             0.05    0.005   0.0005
      #   slew RMSE [deg]         0.363   0.038   0.033    (0.034 without compensation)
      #   steady state [deg]      0.0335  0.0349  0.0348   (0.0339 without compensation)
      # The steady state does not depend on c_k (README, Simulation: backlash).
      jump_gain: 0.0005
      adaptation: {enabled: true, rate: 1.0e-2}
  - include: modules/actuators/hiab033_lift_cylinder.yaml
  - include: modules/actuators/hiab033_tilt_cylinder.yaml
# P-II's rig carries a gripper of 90 kg with a 150 kg load (P-II section 7, item 7). Here the
# gripper of P-I (modules/tools/hiab033_gripper.yaml) is fixed at the tip of the tilt boom
# (where the extension starts, retracted) instead of hanging from passive joints: the slew
# moves in the horizontal plane and P-II reports no sway. Its centre of mass and the load's
# hang 0.35 m and 0.45 m below the tip at the P-II pose (lift 0.3, tilt -1.2 rad), i.e. at
# [0.2742, -0.2176, 0] and [0.3525, -0.2797, 0] in the tilt boom's frame. Slew inertia at the
# pose 2 387 kg m^2 (422 without).
tool:
  include: modules/tools/hiab033_gripper.yaml
  parent: tilt_boom
  origin: {xyz: [1.20, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}
  inertial: {com: [0.2742, -0.2176, 0.0]}
  payload: {com: [0.3525, -0.2797, 0.0]}
