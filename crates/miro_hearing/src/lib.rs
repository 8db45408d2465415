//! MiRo-E's hearing, sans-IO: 4-channel 20 kHz microphone blocks in, sound events with a
//! direction out, as `EngagementLearner` does it in `miro_rl_core`: the caller hands
//! [`Hearing::handle`] an [`Input`] and the time it happened, and gets [`Event`]s back. Nothing
//! here reads a clock, a file or the network.
//!
//! - Onsets: a fast power envelope of the two ears against an adaptive background level, a
//!   threshold in dB and a refractory time.
//! - Direction: GCC-PHAT between the ears over a window of several blocks round the onset,
//!   refined below one sample; azimuth = asin(lag * c / d) (REP 103: 0 ahead, positive left).
//!   Front/back from the lags from the head microphones to the tail microphone.
//! - [`synth`] makes synthetic blocks from sources in a room (tests, the mock robot).

pub mod config;
pub mod eval;
pub mod gcc;
pub mod geometry;
pub mod hearing;
pub mod synth;

pub use config::{HearingConfig, HearingFile, Refine, WhileMoving};
pub use geometry::{MicArray, BLOCK_LEN, BLOCK_SAMPLES, BLOCK_SECONDS, SAMPLE_RATE};
pub use hearing::{Event, Hearing, Input, Motors, Refusal, Sound, Stats};
pub use synth::{Motion, MotorNoise, RobotPose, Source, Synth, SynthConfig};
