# A region of interest in an image, in coordinates normalised to [0, 1] of the source image:
# (xmin, ymin) the top-left corner, (xmax, ymax) the bottom-right; c the confidence, 0..1.
# The header stamp is the source image's acquisition time.
Header header
float32 xmin
float32 ymin
float32 xmax
float32 ymax
float32 c
