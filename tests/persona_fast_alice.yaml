# The shipped persona with faster pats and shorter episodes, for rostests.
# A synthetic user (the paper's Sec. 5.2 test person): likes the robot to respond to sound
# after detecting a face or tracking a ball, and to track a ball after responding to sound or
# at the start of an episode.
name: alice
faces: [obama2.jpg, obama3.jpg]   # White House photos (public domain); enrolled from obama.jpg
description: responds-to-sound after ball or face; ball after sound or at the outset (paper Fig. 4)
likes:                         # motion state -> the action she pats the head for
  inactive: track_ball
  tracking_ball: respond_to_sound
  responding_to_sound: track_ball
  detecting_face: respond_to_sound
head_pat_probability: 0.95
stray_pat_probability: 0.0     # none in the rostests: a stray pat can lock in a wrong action (see README)
body_pat_probability: 0.2
episode_steps: [8, 10]
pat_delay: [0.3, 0.7]
