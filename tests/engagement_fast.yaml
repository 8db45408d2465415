# The engagement config for rostests: the paper's learning parameters, shorter actions, and a
# lower starting temperature (5) so two minutes of simulated interaction show learning.
engagement:
  learning_rate: 0.5
  discount: 0.9
  initial_temperature: 5.0
  temperature_discount: 0.9
  min_temperature: 1.0
  head_pat_reward: 10.0
  action_duration: 1.2
  reward_window: 0.4
  # Seconds without a `person` message before the person has left (the episode ends): a face
  # leaves the cameras' view now and then while the robot tracks a ball or turns to a sound.
  person_timeout: 3.0
  unknown_person: guest
  persons: [alice, bob]
