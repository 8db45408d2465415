# One face in one camera frame, as the vision node sees it (an element of Faces).
float32[4] bbox            # x, y, width, height in pixels of the full frame (origin top left)
float32 score              # detection score (the detector's own scale; higher is surer)
uint32 track               # face track id, stable while the face stays in view
string id                  # enrolled person id, "_guest" for a face that matches no one, "" not yet recognised
float32 distance           # embedding distance to the best match (the model's metric); NaN if not recognised
float32 threshold          # the distance under which a match is accepted
float32 confidence         # 0..1 match confidence of `id` (0 for a guest or an unrecognised face)
float32 bearing            # rad, camera frame, positive to the left (REP 103)
float32 elevation          # rad, camera frame, positive up

# Constants: the words of the string fields above, one definition each in miro_e::vocab /
# miro_rl_core::vocab (checked both ways by miro_rl_nodes' vocab test). A string constant's
# value is the rest of its line, so no comment follows one.
# id: a face that matches no one enrolled
string GUEST=_guest
