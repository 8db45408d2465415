//! MiRo-E's eyes, sans-IO: no ROS, no files, no clock. Camera frames (JPEG bytes) come in, percepts
//! (faces with tracks and identities, the ball with bearing and range) go out.
//!
//! - `annotate`: the debug picture (face boxes with names, the ball's circle).
//! - `frame`: JPEG decode (at reduced scale where that is enough), format and size checks, JPEG encode.
//! - `camera`: MiRo-E's camera model: pixels to bearing/elevation, ball range from its known diameter.
//! - `ball`: the ball detector (HSV threshold; imageproc's morphology and connected components; circle fit).
//! - `synth`: renders synthetic frames (face photos pasted at a box, a shaded ball) for the mock and tests.
//! - `stage`: photos and balls placed in 3-D in front of a camera, projected into a `synth` scene.
//! - `face`: face detection (rustface, its model embedded) and the `FaceEncoder` trait.
//! - `gallery`: enrolled people's embeddings, matching with a threshold (`_guest` when no one matches).
//! - `track`: face tracks across frames; recognition per new or unconfirmed track, identity smoothing.
//! - `pipeline`: `Vision::handle(input, now, &mut events)`: all of the above in one state machine.
//! - `worker`: what the vision node's worker does without ROS: the frame queue (newest per camera, at most
//!   `max_rate`), status counts, request answers and log lines from the pipeline's events.

pub mod annotate;
pub mod ball;
pub mod camera;
pub mod face;
pub mod frame;
pub mod gallery;
pub mod pipeline;
pub mod stage;
pub mod synth;
pub mod track;
pub mod worker;
