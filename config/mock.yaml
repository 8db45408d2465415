# mock_miro private params (~...).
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
