# What the robot is doing, as the bridge reports it (at 10 Hz and on every change).
Header header
string behaviour           # idle, play, track_ball, respond_to_sound, detect_face, go_to_dock, docked
string energy_mode         # "playing" or "charging" (docked)
string engagement_state    # inactive, tracking_ball, responding_to_sound, detecting_face
uint64 action_seq          # EngagementAction.seq of the action under way; 0: none
bool at_dock
