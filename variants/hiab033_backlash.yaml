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
      adaptation: {enabled: true, rate: 1.0e-2}
  - include: modules/actuators/hiab033_lift_cylinder.yaml
  - include: modules/actuators/hiab033_tilt_cylinder.yaml
