# Lift cylinder through the column/boom triangle. L ranges over [0.780, 1.387] m for the
# lift joint limits with these pin distances.
name: lift_cylinder
kind: triangle_cylinder
joint: lift
cylinder: {include: ../cylinders/hiab033_lift_tilt.yaml}
valve: {include: ../valves/ng6_40lpm.yaml}
mount: {a: 0.45, b: 1.0, phi0: 1.40}
control:
  force_gain: 3.0e-6        # P-I Table 1 (k_f1) [m^2/(N s)]
  velocity_gain: 0.03       # P-I Table 1 (k_x1) [m]
