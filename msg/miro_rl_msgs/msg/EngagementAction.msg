# The engagement learner chose an action: the bridge carries it out.
Header header
uint64 seq                 # rises by one per action
string person              # whose table chose it ("_guest" for an unregistered face)
string state               # the motion state it was chosen in
string action              # "track_ball", "respond_to_sound" or "detect_face"
float64[] probabilities    # softmax probabilities of the three actions, in EngagementStatus.actions order
float64 temperature

# Constants: the words of the string fields above, one definition each in miro_e::vocab /
# miro_rl_core::vocab (checked both ways by miro_rl_nodes' vocab test). A string constant's
# value is the rest of its line, so no comment follows one.
# person: an unregistered face's shared table
string GUEST=_guest
# state
string STATE_INACTIVE=inactive
string STATE_TRACKING_BALL=tracking_ball
string STATE_RESPONDING_TO_SOUND=responding_to_sound
string STATE_DETECTING_FACE=detecting_face
# action
string ACTION_TRACK_BALL=track_ball
string ACTION_RESPOND_TO_SOUND=respond_to_sound
string ACTION_DETECT_FACE=detect_face
