# The ball in one camera frame (published for every processed frame, seen or not).
Header header              # stamp of the camera frame; frame_id the camera's optical frame
string camera              # CAMERA_LEFT or CAMERA_RIGHT
string CAMERA_LEFT=left
string CAMERA_RIGHT=right
bool seen
float32[2] centre          # pixels of the full frame
float32 radius             # pixels
float32 score              # 0..1 roundness/fill of the blob
float32 bearing            # rad, camera frame, positive to the left (REP 103)
float32 elevation          # rad, camera frame, positive up
float32 range              # m, from the ball's known diameter
uint32 width               # frame size in pixels
uint32 height
