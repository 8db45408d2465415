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
