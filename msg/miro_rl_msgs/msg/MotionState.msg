# What the robot is doing, as the bridge reports it (at 10 Hz and on every change).
Header header
string behaviour           # idle, play, track_ball, respond_to_sound, detect_face, go_to_dock, docked
string energy_mode         # "playing" or "charging" (docked)
string engagement_state    # inactive, tracking_ball, responding_to_sound, detecting_face
uint64 action_seq          # EngagementAction.seq of the action under way; 0: none
bool at_dock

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
# energy_mode
string ENERGY_MODE_PLAYING=playing
string ENERGY_MODE_CHARGING=charging
# engagement_state
string ENGAGEMENT_STATE_INACTIVE=inactive
string ENGAGEMENT_STATE_TRACKING_BALL=tracking_ball
string ENGAGEMENT_STATE_RESPONDING_TO_SOUND=responding_to_sound
string ENGAGEMENT_STATE_DETECTING_FACE=detecting_face
