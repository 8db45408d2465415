# hearing node private params (~..., miro_rl_nodes::iface::hearing::Params). Every key is optional;
# these are the defaults.
level_rate: 10.0          # Hz: audio_level messages (each the mean over the blocks since the last)
max_jitter: 0.1           # s: a mics block arriving further than this from 25 ms after the last breaks the stream
motors:                   # above these the robot's own motors count as running (motor noise)
  wheel_speed: 0.01       # m/s, |sensors/odom twist.linear.x|
  turn_speed: 0.05        # rad/s, |sensors/odom twist.angular.z|
  joint_speed: 0.1        # rad/s, the fastest sensed lift, yaw or pitch (sensors/kinematic_joints)
hearing:                  # miro_hearing::HearingConfig
  onset_threshold_db: 2.5 # an onset: the ears' fast power this many dB over the background
  min_level: 0.0005       # ... and above this RMS, fraction of full scale
  refractory: 0.5         # s: no second onset within this
  window: 2048            # samples per channel analysed round an onset (about 0.1 s)
  min_confidence: 0.05    # events below this confidence are not reported
  while_moving: ignore    # ignore (as MiRo's demo does) or flag sounds heard while the motors run
  motor_holdoff: 0.3      # s after the motors stop that still counts as moving
