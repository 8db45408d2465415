# The battery learner's decision, published (latched) whenever it changes, with its reason.
Header header
string action          # "play" or "go_to_dock"
string mode            # the motion state it was read for: "playing" or "charging"
uint8 level            # battery level 0..6 the voltage maps to
float32 voltage        # the (filtered) voltage, volts
float64 q_play         # Q(state, play)
float64 q_dock         # Q(state, go_to_dock)
string reason          # one readable line: why
