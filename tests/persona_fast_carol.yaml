# A visitor who is not enrolled in the gallery: the vision node must see her as _guest, never as
# alice or bob. Her face is scikit-image's astronaut photo (Eileen Collins, NASA, public domain).
name: carol
description: not enrolled; likes sound, then the ball
faces: [astronaut.png]
likes:
  inactive: respond_to_sound
  tracking_ball: respond_to_sound
  responding_to_sound: track_ball
  detecting_face: track_ball
head_pat_probability: 0.95
stray_pat_probability: 0.0
body_pat_probability: 0.2
episode_steps: [8, 10]
pat_delay: [0.3, 0.7]
