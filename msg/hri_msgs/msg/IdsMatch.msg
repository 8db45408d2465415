# A candidate association between two ids (e.g. a face and a person), with its confidence;
# a confidence of 0.0 says the two are not associated (the face was lost).
int8 UNSET=0
int8 PERSON=1
int8 FACE=2
int8 BODY=3
int8 VOICE=4
string id1
int8 id1_type
string id2
int8 id2_type
float32 confidence
