# The shipped persona with faster pats and shorter episodes, for rostests.
# A synthetic user who likes being looked at: face detection from rest, after a ball and after
# sound, and sound after a face. He prefers something else from alice in three of four states.
name: bob
faces: [biden.jpg]             # White House photo (public domain); the only one: also the one bob is enrolled from
description: likes the robot to look for his face; answers faces with sound
likes:
  inactive: detect_face
  tracking_ball: detect_face
  responding_to_sound: detect_face
  detecting_face: respond_to_sound
head_pat_probability: 0.95
stray_pat_probability: 0.0     # none in the rostests: a stray pat can lock in a wrong action (see README)
body_pat_probability: 0.2
episode_steps: [8, 10]
pat_delay: [0.3, 0.7]
