# Fixed base, z up. Gravity is the physical acceleration (pointing down).
kind: fixed
name: base
gravity: [0.0, 0.0, -9.81]
