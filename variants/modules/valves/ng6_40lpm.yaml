# NG6 servo solenoid valve, 40 l/min at 3.5 MPa per notch (thesis rigs).
nominal_flow: 6.6667e-4
nominal_pressure_drop: 3.5e6
natural_frequency: 30.0
damping: 0.707
