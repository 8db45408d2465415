# Engagement level (paper Sec. 4.2). Loaded by `miro-rl simulate-engagement --config` and, with
# <rosparam>, by the engagement_learner node under ~engagement/...
engagement:
  learning_rate: 0.5           # the paper's parameters
  discount: 0.9
  initial_temperature: 100.0
  temperature_discount: 0.9    # a body pat multiplies the temperature by this
  min_temperature: 1.0        # ours: keeps every action possible (paper: non-zero probabilities)
  head_pat_reward: 10.0
  action_duration: 4.0         # seconds one action runs (ours)
  reward_window: 1.5           # seconds after it ends that a head pat still rewards it (ours)
  # Seconds without a `person` message before the person has left (the episode ends): a face
  # leaves the cameras' view now and then while the robot tracks a ball or turns to a sound.
  person_timeout: 5.0
  # A face that is not a registered person: guest (learn in a shared `_guest` table),
  # ignore (do not engage), or register (give the newcomer a table of their own).
  unknown_person: guest
  persons: [alice, bob]        # registered persons: one table each
