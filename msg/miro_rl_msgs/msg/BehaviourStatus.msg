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
string[] stale             # the streams that are stale or missing now (cliff, sonar, odometry; master: the ROS master)
uint64 rejected            # percepts and readings refused so far
float32 energy_decision_age    # s since the energy decision acted on arrived (latched, sent on change only); +inf: none yet
float32 engagement_action_age  # s since the engagement action acted on arrived; +inf: none yet
float32 faces_age              # s since the last valid faces message (one per processed frame); +inf: none yet
float32 ball_age               # s since the last valid ball message (one per processed frame); +inf: none yet
float32 sound_age              # s since the last valid sound event (one per onset); +inf: none yet

# Constants: the words of the string fields above, one definition each in miro_e::vocab /
# miro_rl_core::vocab (checked both ways by miro_rl_nodes' vocab test). A string constant's
# value is the rest of its line, so no comment follows one.
# behaviour
string BEHAVIOUR_IDLE=idle
string BEHAVIOUR_PLAY=play
string BEHAVIOUR_TRACK_BALL=track_ball
string BEHAVIOUR_RESPOND_TO_SOUND=respond_to_sound
string BEHAVIOUR_DETECT_FACE=detect_face
string BEHAVIOUR_GO_TO_DOCK=go_to_dock
string BEHAVIOUR_DOCKED=docked
# activity
string ACTIVITY_IDLE=idle
string ACTIVITY_PLAYING=playing
string ACTIVITY_SEARCHING_BALL=searching_ball
string ACTIVITY_TRACKING_BALL=tracking_ball
string ACTIVITY_LISTENING=listening
string ACTIVITY_ORIENTING_TO_SOUND=orienting_to_sound
string ACTIVITY_FACING_SOUND=facing_sound
string ACTIVITY_SCANNING_FOR_FACE=scanning_for_face
string ACTIVITY_HOLDING_FACE=holding_face
string ACTIVITY_GOING_TO_DOCK=going_to_dock
string ACTIVITY_AVOIDING_OBSTACLE=avoiding_obstacle
string ACTIVITY_DOCKED=docked
# motion_state
string MOTION_STATE_INACTIVE=inactive
string MOTION_STATE_TRACKING_BALL=tracking_ball
string MOTION_STATE_RESPONDING_TO_SOUND=responding_to_sound
string MOTION_STATE_DETECTING_FACE=detecting_face
# event
string EVENT_ACTIVITY=activity
string EVENT_OUTCOME=outcome
string EVENT_SAFETY=safety
string EVENT_REJECTED=rejected
string EVENT_STATUS=status
# last_outcome (successes, then failures)
string OUTCOME_BALL_REACHED=ball_reached
string OUTCOME_FACED_SOUND=faced_sound
string OUTCOME_FACE_HELD=face_held
string OUTCOME_DOCK_REACHED=dock_reached
string OUTCOME_BALL_NOT_FOUND=ball_not_found
string OUTCOME_BALL_LOST=ball_lost
string OUTCOME_FACE_NOT_FOUND=face_not_found
string OUTCOME_FACE_LOST=face_lost
string OUTCOME_DOCK_BLOCKED=dock_blocked
# safety_event
string SAFETY_STALE_CLIFF=stale_cliff
string SAFETY_STALE_SONAR=stale_sonar
string SAFETY_STALE_ODOMETRY=stale_odometry
string SAFETY_RECOVERED_CLIFF=recovered_cliff
string SAFETY_RECOVERED_SONAR=recovered_sonar
string SAFETY_RECOVERED_ODOMETRY=recovered_odometry
string SAFETY_CLIFF=cliff
string SAFETY_CLIFF_CLEARED=cliff_cleared
string SAFETY_OBSTACLE=obstacle
string SAFETY_OBSTACLE_CLEARED=obstacle_cleared
string SAFETY_MASTER_LOST=master_lost
string SAFETY_MASTER_BACK=master_back
# stale
string STALE_CLIFF=cliff
string STALE_SONAR=sonar
string STALE_ODOMETRY=odometry
string STALE_MASTER=master
