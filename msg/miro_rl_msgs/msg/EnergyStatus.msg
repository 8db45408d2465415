# The battery learner's status and table (latched, and at ~status_rate).
Header header
string mode                # "playing" or "charging"
uint8 level
float32 voltage
string action              # the decision in force
float64[] q_play           # playing state, index = battery level 0..6
float64[] q_dock
int8 threshold_level       # highest level at which the dock is preferred while playing; -1: none
float32 threshold_voltage  # the voltage below which it goes to charge; NaN: none
float64 epsilon            # exploration rate of online learning
uint64 episodes            # episodes learned (simulation and online)
uint64 online_updates      # Q-updates learned on the robot
bool learning_online
bool frozen
uint64 rejected_readings   # battery messages refused (NaN, absurd values)
float32 battery_age        # s since the last valid battery reading; +inf: none yet
float32 motion_state_age   # s since the last valid motion state; +inf: none yet
string[] stale             # inputs stale now: battery (~battery_stale_after), motion_state (~motion_state_stale_after)

# Constants: the words of the string fields above, one definition each in miro_e::vocab /
# miro_rl_core::vocab (checked both ways by miro_rl_nodes' vocab test). A string constant's
# value is the rest of its line, so no comment follows one.
# mode
string MODE_PLAYING=playing
string MODE_CHARGING=charging
# action
string ACTION_PLAY=play
string ACTION_GO_TO_DOCK=go_to_dock
# stale: the inputs that can go stale
string STALE_BATTERY=battery
string STALE_MOTION_STATE=motion_state
