# Gripper object (P-I object 4): 90 kg, carrying a 150 kg payload (PAPER_RESULTS.md),
# fixed 0.21 m below the second passive joint (l2). Free space: no contact force.
name: gripper
parent: grapple_link2
origin: {xyz: [0.0, -0.21, 0.0], rpy: [0.0, 0.0, 0.0]}
inertial:
  mass: 90.0
  com: [0.0, -0.35, 0.0]
  inertia: [[4.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 4.0]]
payload:
  mass: 150.0
  com: [0.0, -0.45, 0.0]
environment: free_space
control:
  velocity_gain: 5.0
