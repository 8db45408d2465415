# A synthetic user who likes being looked at: face detection from rest, after a ball and after
# sound, and sound after a face. He prefers something else from alice in three of four states.
name: bob
faces: [biden.jpg]             # what the mock's cameras show (White House photo, public domain)
description: likes the robot to look for his face; answers faces with sound
likes:
  inactive: detect_face
  tracking_ball: detect_face
  responding_to_sound: detect_face
  detecting_face: respond_to_sound
head_pat_probability: 0.8
stray_pat_probability: 0.02
body_pat_probability: 0.25
episode_steps: [10, 20]
pat_delay: [0.5, 2.5]
