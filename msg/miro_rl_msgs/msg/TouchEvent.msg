# A touch gesture the bridge decoded from MiRo-E's touch bitmasks.
Header header
string kind                # "head_pat", "body_pat" or "end_signal"
