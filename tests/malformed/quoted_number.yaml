# MISTAKE: a number written as a quoted string ("180") is refused, not coerced.
name: quoted_number
links:
  - include: parts/../../../variants/modules/links/hiab033_column.yaml
    inertial:
      mass: "180"
      com: [0.05, 0.0, 0.55]
      inertia: [[12.0, 0.0, 0.0], [0.0, 12.0, 0.0], [0.0, 0.0, 4.5]]
