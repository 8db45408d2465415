# A recognised person: published by a face recogniser (the mock robot stands in for one) for as
# long as the person is in view; the learner treats ~person_timeout seconds of silence as gone.
Header header
string id                  # registered person id: ASCII letters, digits, '-', '_', '.'
float32 confidence         # 0..1
