# A sound event the hearing node detected in MiRo-E's microphones (one per onset).
Header header              # stamp: the onset's time (ROS time); frame_id "head"
float32 azimuth            # rad in the head frame (0 straight ahead of the head), positive to the left (REP 103)
float32 azimuth_body       # rad in the body frame (azimuth + the head's yaw when it was heard)
float32 elevation          # rad, positive up; NaN: not measured (MiRo-E's four microphones cannot tell it)
float32 level              # mean |x| of the two ears over the analysis window, fraction of full scale
float32 snr_db             # the window's power over the background level, dB
float32 confidence         # 0..1
bool front_back_resolved   # the centre and tail microphones told front from back (else the front candidate)
bool during_motion         # heard while (or just after) the robot's own motors ran
