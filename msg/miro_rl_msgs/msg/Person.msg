# A recognised person: published by the vision node (or, with mock.launch vision:=false, by the
# mock robot) for as long as the person is in view; the learner treats person_timeout seconds of
# silence as gone.
Header header
string id                  # enrolled person id: ASCII letters, digits, '-', '_', '.'; or GUEST
# GUEST: a face that matches no one enrolled (a string constant is the rest of its line: no comment
# may follow it, so this one is above)
string GUEST=_guest
float32 confidence         # 0..1
