# Servo solenoid valve, 20 l/min at 3.5 MPa per notch: half the NG6 of the thesis rigs. The
# wrist of hiab033_wrist uses it so that its peak command is about 70 % on P-IV's moves, as on
# P-IV's rig (whose 40 l/min valves drive helical actuators displacing about twice ours; P-IV
# gives the valve but not the actuators' displacement).
nominal_flow: 3.3333e-4
nominal_pressure_drop: 3.5e6
natural_frequency: 30.0
damping: 0.707
