# Extension cylinder driving the telescope directly: piston position = joint coordinate.
name: extension_cylinder
kind: linear_cylinder
joint: telescope
offset: 0.0
cylinder: {include: ../cylinders/hiab033_extension.yaml}
valve: {include: ../valves/ng6_40lpm.yaml}
control:
  force_gain: 8.0e-9        # XS 031 extension gains (HYDRAULIC_CRANE_PARAMETERS.md)
  velocity_gain: 1.0e-3
