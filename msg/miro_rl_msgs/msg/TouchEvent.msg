# A touch gesture the bridge decoded from MiRo-E's touch bitmasks.
Header header
string kind                # "head_pat", "body_pat" or "end_signal"

# Constants: the words of the string fields above, one definition each in miro_e::vocab /
# miro_rl_core::vocab (checked both ways by miro_rl_nodes' vocab test). A string constant's
# value is the rest of its line, so no comment follows one.
# kind
string KIND_HEAD_PAT=head_pat
string KIND_BODY_PAT=body_pat
string KIND_END_SIGNAL=end_signal
