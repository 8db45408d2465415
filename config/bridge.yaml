# miro_bridge private params (~...). See README "Nodes" for every param.
control_rate: 50.0        # Hz: control frames to /<robot>/control/*, as the MDK's RobotInterface sends them
motion_rate: 10.0         # Hz: motion_state reports (and on every change)
action_timeout: 8.0       # s: an engagement action runs at most this long without a new one
touch:
  debounce: 0.25          # s a pad group must stay released before a new contact counts
  head_mask: 0x3FFF       # all 14 head pads
  body_mask: 0x3FF0       # the MDK masks out the central line (bits 0-3): MiRo strokes itself there
  # The user's end-of-episode signal: a stroke along one body line (bits 4-8 or 9-13), over at
  # least this many pads in order, taking at most stroke_max_duration seconds.
  stroke_min_pads: 4
  stroke_max_duration: 2.5
master_period: 0.5        # s between polls of the ROS master (0: no watch)
status_rate: 1.0          # Hz: behaviour/status reports (and on every activity, outcome and safety change)
# The closed-loop behaviours and the safety rules (miro_e::controller::ControllerConfig; every key
# optional, these are the defaults). The dock is ~dock (config/dock.yaml), not controller/dock.
controller:
  safety:
    cliff_threshold: 0.4  # a cliff sensor below this (0..1, high = floor) sees no floor: no forward motion
    sonar_slow: 0.25      # m: forward speed falls linearly from here ...
    sonar_stop: 0.10      # m: ... to zero here (as MiRo's demo)
    stale_after: 0.5      # s without a cliff, sonar or odometry reading: wheels stopped
    zero_means_near: false # true: a sonar reading of exactly 0 means "too close" (stop), not "nothing"
    master_timeout: 1.5   # s without an answer from the ROS master (polled every ~master_period): wheels stopped
  head:
    scan_amplitude: 0.8   # rad either side while scanning
    scan_period: 4.0      # s per sweep
    turn_gain: 2.5        # body turn rate per rad of bearing error, 1/s
    max_turn: 1.5         # rad/s
  ball:
    approach_distance: 0.2 # m from the cameras: where track_ball stops
    max_speed: 0.2        # m/s
    lost_after: 1.0       # s without a ball percept: lost, search
    report_lost_after: 8.0 # s of searching before ball_lost / ball_not_found is reported
  sound:
    min_confidence: 0.3   # sound events below this are ignored
    facing_tolerance: 0.08726646259971647 # rad (5 degrees): faced_sound
  face:
    lost_after: 1.0
    report_lost_after: 4.0
    blink_period: 4.0     # s between blinks
  avoid:                  # going to the dock round obstacles and edges
    block_range: 0.15     # m of sonar (or a cliff): blocked, back off and go round
    max_retries: 8        # blocks before dock_blocked is reported (it goes on trying)
