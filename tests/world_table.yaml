# The mock's world for the safety rostest: a 2 m x 2 m table top (edges all round), a row of books
# (a wall) on it, and nothing to hear. The bridge's dock is set past the +x edge.
world:
  edges:
    - {x: 1.0, y: 0.0, nx: 1.0, ny: 0.0}
    - {x: -1.0, y: 0.0, nx: -1.0, ny: 0.0}
    - {x: 0.0, y: 1.0, nx: 0.0, ny: 1.0}
    - {x: 0.0, y: -1.0, nx: 0.0, ny: -1.0}
  walls:
    - {x0: 0.55, y0: -0.95, x1: 0.55, y1: -0.2}
  sounds: []
