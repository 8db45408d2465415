# The battery learner's decision, published (latched) whenever it changes, with its reason.
Header header
string action          # "play" or "go_to_dock"
string mode            # the motion state it was read for: "playing" or "charging"
uint8 level            # battery level 0..6 the voltage maps to
float32 voltage        # the (filtered) voltage, volts
float64 q_play         # Q(state, play)
float64 q_dock         # Q(state, go_to_dock)
string reason          # one readable line: why
bool stale             # based on stale battery data: no valid reading for ~battery_stale_after (the last decision kept)
float32 battery_age    # s since the last valid battery reading; +inf: none yet

# Constants: the words of the string fields above, one definition each in miro_e::vocab /
# miro_rl_core::vocab (checked both ways by miro_rl_nodes' vocab test). A string constant's
# value is the rest of its line, so no comment follows one.
# action
string ACTION_PLAY=play
string ACTION_GO_TO_DOCK=go_to_dock
# mode
string MODE_PLAYING=playing
string MODE_CHARGING=charging
