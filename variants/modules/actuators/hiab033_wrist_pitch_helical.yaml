# Helical rotary actuator of wrist joint 2 (P-IV open chain 2): piston travel u q
# (eqs. 12-14), piston force tau / u (eqs. 55-57), zero angle at mid-stroke.
name: wrist_pitch_actuator
kind: helical_rotary
joint: wrist_pitch
gear_ratio: 0.0477          # u_2 = lead / (2 pi) = 0.30 m / (2 pi) [m/rad]
cylinder: {include: ../cylinders/helical_wrist_180.yaml}
valve: {include: ../valves/ng6_40lpm.yaml}   # P-IV: NG6, 40 l/min at 3.5 MPa, all wrist joints
control:
  force_gain: 2.0e-8        # [m^2/(N s)], the arm's XS 031 value as a start
  velocity_gain: 5.0e-3     # [m]
