# Where the robot charges, on the odometry frame. MiRo-E has no dock: "go to dock" drives here and
# asks for a charge (eyes half closed, red LEDs). The mock robot charges when it stands here.
dock:
  x: 0.0
  y: 0.0
  radius: 0.12            # m: within this the robot is at the dock
  speed: 0.2              # m/s towards it
