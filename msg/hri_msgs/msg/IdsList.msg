# The ids of the humans (faces, bodies, voices or persons) tracked now (REP-155).
Header header
string[] ids
