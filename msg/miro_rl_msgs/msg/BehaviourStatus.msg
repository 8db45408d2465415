# What the closed-loop behaviour is doing, from the bridge: on every change (activity, outcome,
# safety state) and at ~status_rate.
Header header
string behaviour           # idle, play, track_ball, respond_to_sound, detect_face, go_to_dock, docked
string activity            # idle, playing, searching_ball, tracking_ball, listening, orienting_to_sound,
                           # facing_sound, scanning_for_face, holding_face, going_to_dock, avoiding_obstacle, docked
string motion_state        # inactive, tracking_ball, responding_to_sound, detecting_face (what the learners see)
string event               # what changed: activity, outcome, safety, rejected or status (periodic)
string last_outcome        # ball_reached, faced_sound, face_held, dock_reached, ball_not_found, ball_lost,
                           # face_not_found, face_lost, dock_blocked; empty: none yet in this behaviour
bool last_success          # whether last_outcome is a success
string safety_event        # the last safety event: stale_cliff, recovered_sonar, cliff, cliff_cleared, obstacle, obstacle_cleared, ...
bool wheels_stopped        # a sensor stream is stale or missing: the wheels are stopped
bool cliff                 # a cliff sensor sees no floor: no forward motion
bool obstacle              # the sonar sees something at or inside the stop range: no forward motion
float32 sonar_range        # m; +inf: nothing in range
string[] stale             # the streams that are stale or missing now (cliff, sonar, odometry)
uint64 rejected            # percepts and readings refused so far
