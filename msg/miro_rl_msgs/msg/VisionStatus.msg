# The vision node's status (latched, and at ~status_rate).
Header header
uint64 frames              # camera frames received
uint64 processed           # frames decoded and looked at (the rest skipped to keep up)
uint64 refused             # frames refused: corrupt, truncated, empty, oversized, wrong format
string last_refusal        # why the last refused frame was refused
uint32 tracks              # face tracks open now
uint64 recognitions        # face encodings computed
string[] enrolled          # persons in the gallery
string gallery             # gallery file
string enrolling           # person being enrolled now; empty: none
float32 mean_frame_ms      # mean processing time of a frame
