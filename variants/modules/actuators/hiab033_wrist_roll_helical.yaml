# Helical rotary actuator of wrist joint 1 (P-IV open chain 1): piston travel u q
# (eqs. 12-14), piston force tau / u (eqs. 55-57), zero angle at mid-stroke.
name: wrist_roll_actuator
kind: helical_rotary
joint: wrist_roll
gear_ratio: 0.0477          # u_1 = lead / (2 pi) = 0.30 m / (2 pi) [m/rad]
cylinder: {include: ../cylinders/helical_wrist_360.yaml}
valve: {include: ../valves/ng6_40lpm.yaml}   # P-IV: NG6, 40 l/min at 3.5 MPa, all wrist joints
control:
  # Tuned in closed loop on wrist_fixed_tip (README): the arm's XS 031 k_x = 5e-3 leaves
  # 0.72 deg RMS on the roll joint; k_x = 0.02 / 0.05 / 0.1 give 0.15 / 0.04 deg / a limit
  # cycle. k_f = 1e-8 and 2e-8 track alike, 1e-7 saturates the valve in a limit cycle.
  force_gain: 2.0e-8        # [m^2/(N s)]
  velocity_gain: 0.05       # [m]
