# Slew rack-and-pinion (P-II): zero slew angle at mid-stroke, 0.09 m of rack per radian.
name: slew_actuator
kind: rack_and_pinion
joint: slew
gear_ratio: 0.09
rack_mass: 15.0
cylinder: {include: ../cylinders/hiab033_slew_rack.yaml}
valve: {include: ../valves/ng6_12lpm.yaml}
control:
  force_gain: 5.4e-8        # P-II experiments
  velocity_gain: 0.036      # P-II experiments
