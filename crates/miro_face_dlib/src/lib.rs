//! dlib face encoder (being written).
