# Tilt cylinder through the lift-boom/jib triangle.
name: tilt_cylinder
kind: triangle_cylinder
joint: tilt
cylinder: {include: ../cylinders/hiab033_lift_tilt.yaml, dead_volume_a: 4.0e-3, dead_volume_b: 4.0e-3}
valve: {include: ../valves/ng6_40lpm.yaml}
mount: {a: 0.45, b: 1.0, phi0: 2.90}
control:
  force_gain: 1.3e-6        # P-I Table 1 (k_f2)
  velocity_gain: 0.043      # P-I Table 1 (k_x2)
