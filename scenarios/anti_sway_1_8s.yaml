# P-I: the gripper's centre of mass driven 0.4 m outwards by a quintic ramp of 1.8 s, then held.
# P-I moves its gripper from 2.4 m to 2.8 m in its crane's coordinates; our arm model reaches
# 3.4 m at this height with lift and tilt inside their limits: the same 0.4 m stroke. The
# start pose is found by inverse kinematics (lift and tilt), the load hanging at rest.
# Runs as P-I: the composed VDC with anti-sway against P-I's baseline, the proportional tip
# controller (sway-blind); settling in a 2 % band from the start of the ramp, P-I's definition.
# P-I's anti-sway gain lambda maps to tcp_sway_gain = lambda + tcp_gain (our TCP feedback
# already sees the sway). anti_sway: the gains tuned on this plant (K 1.25, lambda 4);
# anti_sway_pi_gain: P-I's lambda 13 with the variant's K 2. Paper: 3 s with
# anti-sway, 7.5 s baseline (P-I); ours and the gain sweeps in docs/results.md.
name: anti_sway_1_8s
description: gripper 0.4 m outwards in 1.8 s, anti-sway vs P-I's tip P baseline (P-I)
duration_s: 20.0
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
  - kind: vdc
    name: anti_sway
    params: {references.tcp_gain: 1.25, references.tcp_sway_gain: 5.25}
  - kind: vdc
    name: anti_sway_pi_gain
    params: {references.tcp_gain: 2.0, references.tcp_sway_gain: 15.0}
  - kind: p_tip_baseline
    name: baseline
    gains: {lift: 2.0, tilt: 1.0, telescope: 3.0}
    default_gain: 5.0
metrics:
  - {settling_time: tcp.x, threshold: 0.02}
  - sway_peak_deg
  - {speedup: settling_time_s, of: anti_sway, over: baseline}
acceptance:
  - abs(baseline.settling_time_s - 7.5) <= 1.50
  - speedup >= 2.0
  - abs(anti_sway.settling_time_s - 3.0) <= 0.30
