# Piston of the 180-degree helical-gear rotary actuator of the wrist's middle joint (P-IV:
# Eckart E3150-180 class): the 360-degree piston on half the stroke (0.16 m covers
# -pi/2..pi/2 at 0.0477 m/rad).
include: helical_wrist_360.yaml
stroke: 0.16
