# The mock's world for the behaviours rostest: an open floor, a ball, and someone clapping
# (a noise burst every 2.5 s) 1.5 m away behind the robot's start on its left.
world:
  edges: []
  walls: []
  ball: {x: 1.2, y: 0.5}
  sounds:
    - {x: -0.6, y: 1.2, z: 0.4, kind: noise, first: 3.0, every: 2.5, duration: 0.25, level: 3000.0}
  noise_rms: 60.0
