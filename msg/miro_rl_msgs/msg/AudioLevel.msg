# MiRo-E's microphone levels, from the hearing node (at ~level_rate).
Header header              # stamp: the end of the last block averaged
float32[4] mean_abs        # mean |x| per channel (left, right, centre, tail) over the blocks since the last message, fraction of full scale
float32 background         # the hearing's background level (RMS of the two ears), fraction of full scale
bool motors                # the robot's own motors are running (sound events are ignored or flagged)
uint64 blocks              # mics blocks heard since the node started
uint64 refused             # mics blocks refused (wrong length, saturated, dead channel, out of order)
uint64 sounds              # sound events published
