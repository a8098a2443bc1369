# Gripper object on the wrist (P-IV object O, eqs. 15-18, 37-41): 90 kg (P-IV sec. 6),
# fixed to the third wrist link, not actuated in the experiment ("the gripper is unused").
# Free space: ^G F = 0.
name: gripper
parent: wrist_link3
origin: {xyz: [0.15, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}
inertial:
  mass: 90.0
  com: [0.25, 0.0, 0.0]
  inertia: [[1.5, 0.0, 0.0], [0.0, 3.0, 0.0], [0.0, 0.0, 3.0]]
environment: free_space
control:
  velocity_gain: 5.0
