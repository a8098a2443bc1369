# P-I: the gripper's centre of mass driven 0.4 m outwards by a quintic ramp of 1.8 s, then held.
# P-I moves its gripper from 2.4 m to 2.8 m in its crane's coordinates; our arm model reaches
# 3.4 m at this height with lift and tilt inside their limits: the same 0.4 m stroke. The
# start pose is found by inverse kinematics (lift and tilt), the load hanging at rest.
# Anti-sway (the variant's sway gain) against the same controller blind to the sway (sway
# gain = TCP gain, i.e. boom-tip control); settling in a 2 % band, P-I's definition.
name: anti_sway_1_8s
description: gripper 0.4 m outwards in 1.8 s, anti-sway vs sway-blind (P-I)
duration_s: 24.0
initial_q: {slew: 0.0, lift: 0.8, tilt: -1.7, telescope: 0.3}   # the inverse kinematics starts here
initial_tcp:
  p: {x: 3.4, z: -0.3}
  solve: [lift, tilt]
references:
  tcp_waypoints:
    relative: true
    points:
      - {t: 1.0}
      - {t: 2.8, p: {x: 0.4}}
controllers:
  - {kind: vdc, name: anti_sway}
  - kind: vdc
    name: baseline
    params: {references.tcp_sway_gain: references.tcp_gain}
metrics:
  - {settling_time: tcp.x, threshold: 0.02}
  - sway_peak_deg
  - {speedup: settling_time_s, of: anti_sway, over: baseline}
acceptance:
  - speedup >= 2.0
  - anti_sway.sway_peak_deg < baseline.sway_peak_deg
