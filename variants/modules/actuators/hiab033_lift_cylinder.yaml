# Lift cylinder through the column/boom triangle. L ranges over [0.780, 1.387] m for the
# lift joint limits with these pin distances.
name: lift_cylinder
kind: triangle_cylinder
joint: lift
cylinder: {include: ../cylinders/hiab033_lift_tilt.yaml}
valve: {include: ../valves/ng6_40lpm.yaml}
mount: {a: 0.45, b: 1.0, phi0: 1.40}
control:
  # XS 031 gains (HYDRAULIC_CRANE_PARAMETERS.md). The P-I Table 1 values (k_f = 3e-6 /
  # 1.3e-6, k_x = 0.03 / 0.043) saturate the valve on a 1 kN force error with this
  # valve normalisation (u in [-1, 1] at Q_N); measured in closed loop, see README.
  force_gain: 2.0e-8        # [m^2/(N s)]
  velocity_gain: 5.0e-3     # [m]
