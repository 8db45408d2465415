# The engagement learner's status (latched, and at ~status_rate).
Header header
string person              # person of the episode under way; empty: none
string state               # current motion state
string action              # action under way; empty: none
bool paused                # the energy level sent the robot to charge
bool frozen                # exploit only, no learning
uint32 episode_steps
float64 temperature        # the person's softmax temperature
string[] states            # row labels
string[] actions           # column labels
float64[] q                # the person's Q-table, row-major (states x actions)
float64[] probabilities    # softmax probabilities, row-major (states x actions)
string[] persons           # every person with a table
uint64 rejected_inputs     # person and touch messages refused
float32 person_age         # s since the last valid person message; +inf: none yet
float32 energy_decision_age  # s since the last valid energy decision (latched, sent on change only); +inf: none yet
float32 motion_state_age   # s since the last valid motion state; +inf: none yet
string[] stale             # inputs stale now: person (~engagement/person_timeout), motion_state (~motion_state_stale_after)

# Constants: the words of the string fields above, one definition each in miro_e::vocab /
# miro_rl_core::vocab (checked both ways by miro_rl_nodes' vocab test). A string constant's
# value is the rest of its line, so no comment follows one.
# person, persons: an unregistered face's shared table
string GUEST=_guest
# state, states
string STATE_INACTIVE=inactive
string STATE_TRACKING_BALL=tracking_ball
string STATE_RESPONDING_TO_SOUND=responding_to_sound
string STATE_DETECTING_FACE=detecting_face
# action, actions
string ACTION_TRACK_BALL=track_ball
string ACTION_RESPOND_TO_SOUND=respond_to_sound
string ACTION_DETECT_FACE=detect_face
# stale: the inputs that can go stale
string STALE_PERSON=person
string STALE_MOTION_STATE=motion_state
