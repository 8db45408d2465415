# A synthetic user (the paper's Sec. 5.2 test person): likes the robot to respond to sound
# after detecting a face or tracking a ball, and to track a ball after responding to sound or
# at the start of an episode.
name: alice
faces: [obama2.jpg, obama3.jpg]   # what the mock's cameras show (White House photos, public domain; scripts/fetch-models.sh)
description: responds-to-sound after ball or face; ball after sound or at the outset (paper Fig. 4)
likes:                         # motion state -> the action she pats the head for
  inactive: track_ball
  tracking_ball: respond_to_sound
  responding_to_sound: track_ball
  detecting_face: respond_to_sound
head_pat_probability: 0.9      # chance of a head pat when the robot does what she likes
stray_pat_probability: 0.02    # chance of a head pat for anything else
body_pat_probability: 0.15     # chance per action of a body pat ("adapt faster")
episode_steps: [15, 25]        # she gives the end signal after this many actions
pat_delay: [1.0, 3.0]          # seconds into the action when her pat comes
