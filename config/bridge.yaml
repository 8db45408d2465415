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
