# The engagement learner chose an action: the bridge carries it out.
Header header
uint64 seq                 # rises by one per action
string person              # whose table chose it ("_guest" for an unregistered face)
string state               # the motion state it was chosen in
string action              # "track_ball", "respond_to_sound" or "detect_face"
float64[] probabilities    # softmax probabilities of the three actions, in EngagementStatus.actions order
float64 temperature
