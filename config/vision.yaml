# vision node private params (~...). See README "Nodes: vision" for every param.
max_rate: 10.0            # Hz: at most this many frames a second per camera are looked at (newest first; the rest skipped)
status_rate: 1.0          # Hz: vision/status
enroll_duration: 3.0      # s: an ~enroll request with duration 0 collects samples this long
vision:
  max_width: 1920         # frames larger than this are refused
  max_height: 1080
  detector:               # rustface (SeetaFace frontal model, embedded)
    detect_width: 320     # frames are scaled down to this width to look for faces (640x360 -> faces of ~40 px and up)
    min_face_size: 20     # px of the scaled-down frame (rustface's minimum)
    score_threshold: 2.0
    pyramid_scale_factor: 0.8
    window_step: 4
  tracks:
    min_iou: 0.3          # a detection continues a track when the boxes overlap this much ...
    max_centre_distance: 0.5  # ... or their centres are this many box widths apart at most
    lost_after: 1.0       # s unseen before a track is lost
    confirm_votes: 2      # recognitions that must agree before a track's identity is confirmed
    max_votes: 7          # the identity is the majority of the latest votes
    recheck_after: 3.0    # s: a confirmed track is recognised again this often
    retry_after: 0.0      # s between recognitions of an unconfirmed track (0: every frame)
    max_recognitions_per_frame: 2
  enroll:
    sample_interval: 0.3  # s between two samples of the face being enrolled
    max_samples: 8
    min_samples: 3
    max_duration: 60.0
ball:                     # MiRo's blue toy ball, as MiRo's own demo finds it (OpenCV HSV scale: H 0-180)
  hsv_min: [90, 80, 80]
  hsv_max: [150, 255, 255]
  min_radius_px: 4.0
  max_radius_px: 250.0
  min_fill: 0.8
  max_fit_error: 0.08
  min_visible: 0.4
  min_edge_contrast: 40.0
  diameter_m: 0.055       # for the range
  max_width: 640          # frames wider than this are reduced before the ball is looked for
