# Energy level (paper Sec. 4.1). Loaded by `miro-rl --config` and, with <rosparam>, by the
# battery_learner node under its private namespace (~energy/...).
energy:
  learning:                    # the paper's parameters
    learning_rate: 0.1
    discount: 0.9
    initial_epsilon: 0.3
    epsilon_decay: 0.99        # epsilon is multiplied by this after every episode
    max_steps: 500             # an episode also ends when the battery runs flat while playing
    episodes: 200
  environment:
    play_reward: 100.0
    dock_reward: -100.0
    depletion_penalty_per_step: 100.0   # x steps since the robot last left the dock
    # Not in the paper (our choice): one play step drops the battery one level with this
    # probability (a level lasts 5 steps on average, a full pack about 30 steps) ...
    drain_probability: 0.2
    # ... and one step at the dock restores this many levels (capped at 6).
    charge_levels_per_step: 2
  voltage_map:
    # Lowest voltage of levels 1..6 (below the first: level 0). MiRo-E's 4.8 V NiMH pack reads
    # 5.2-5.6 V fresh off the charger and ~4.2 V (1.05 V/cell) at cut-off. The boundary between
    # levels 1 and 2, where the learned Q-values invert, is then 4.4 V: the paper's threshold.
    level_min_voltage: [4.2, 4.4, 4.6, 4.8, 5.0, 5.2]
  on_robot:
    # Rules kept outside the learning on the robot (not in the simulation): at level 0 the robot
    # always goes and charges; once docked it stays until this level (6: full), then the table
    # decides whether to stay or play. 1..6.
    charge_until: 6
