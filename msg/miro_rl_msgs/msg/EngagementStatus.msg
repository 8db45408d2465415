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
