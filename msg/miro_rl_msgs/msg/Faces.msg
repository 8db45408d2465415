# Every face in one camera frame (published for every processed frame, also when empty).
Header header              # stamp of the camera frame; frame_id the camera's optical frame
string camera              # CAMERA_LEFT or CAMERA_RIGHT
string CAMERA_LEFT=left
string CAMERA_RIGHT=right
uint32 width               # frame size in pixels
uint32 height
Face[] faces
