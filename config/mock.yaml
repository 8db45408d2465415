# mock_miro private params (~..., miro_rl_nodes::iface::mock_miro::Params; dock: config/dock.yaml). These are the defaults.
rate: 50.0                # Hz: sensor topics, as MiRo-E publishes them
person_rate: 5.0          # Hz: `person` messages while someone is in view
seed: 0
start_pose: {x: 0.3, y: 0.0, theta: 0.0}
battery:
  full_voltage: 5.4       # V, fresh off the charger (4-cell NiMH)
  empty_voltage: 4.0      # V, flat
  run_time: 21600.0       # s from full to flat at full effort (MiRo-E: 6+ h active)
  idle_fraction: 0.5      # standing still drains half as fast (12+ h standby)
  charge_time: 18000.0    # s from flat to full at the dock (MiRo-E: 5 h)
  noise: 0.003            # V of reading noise
  initial_charge: 1.0
  time_scale: 1.0         # battery seconds per real second; the demo and tests raise it
users:
  away_time: 3.0          # s between one person leaving and the next arriving
  pat_time: 0.3           # s a pat lasts
  stroke_time: 1.0        # s the end-signal stroke takes
publish_ball: false       # true: publish `ball` percepts from the world's geometry (as the vision node would)
ball_rate: 15.0           # Hz of those
mics: true                # publish /<robot>/sensors/mics: 40 blocks/s of 4 x 500 samples at 20 kHz
motor_noise:              # the microphones hear the robot's own motors (miro_hearing::MotorNoise; assumed, not measured):
  wheels: 3000.0          # counts RMS at the ears per m/s forward (0.4 m/s: 1200, -29 dBFS)
  turn: 600.0             # ... per rad/s of body turn
  joints: 300.0           # ... per rad/s of the fastest head joint (lift, yaw, pitch)
  time_constant: 0.08     # s the level takes to follow the speeds (spin-up, spin-down)
  corner_hz: 1500.0       # low-pass corner of the whine
  source: [0.0, 0.0, 0.05] # m, body frame: one source inside the body, heard on all four microphones
# The world round the robot, odometry frame (m, rad; miro_e::room::RoomConfig). The cliff sensors,
# sonar and microphones read it; the body falls (fell=true in mock/summary, and stops) if its centre
# goes over an edge. An open floor by default: edges: [] (a table top: one {x, y, nx, ny} per edge,
# the floor ends beyond the line through (x, y) in the direction (nx, ny)).
world:
  edges: []
  walls: []               # {x0, y0, x1, y1} segments the sonar sees
  obstacles: []           # {x, y, radius}
  ball: {x: 0.9, y: 0.3}  # the ball on the floor (or null); vx, vy to roll it; the cameras draw it here too
  noise_rms: 60.0         # microphones' background noise, counts of 32768
  sounds:                 # sound sources: noise bursts (a clap) or a voice-like tone, now and then
    - {x: 1.0, y: 1.2, z: 0.4, kind: noise, first: 3.0, every: 5.0, duration: 0.2, level: 2500.0, f0: 180.0}
    - {x: -0.5, y: -1.0, z: 1.2, kind: voice, first: 5.5, every: 9.0, duration: 0.6, level: 1500.0, f0: 180.0}
