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
//! - The hearing node's own logic, sans-IO too: [`clock::BlockClock`] places the unstamped mics
//!   blocks in ROS time, [`motors::MotorState`] tells from odometry and the joints whether the
//!   robot's motors run, and [`ears::Ears`] wires both to the hearing (and averages the levels).
//! - [`synth`] makes synthetic blocks from sources in a room (tests, the mock robot).
//!
//! Time: the hearing runs on ROS time ([`miro_rl_core::time::RosTime`]): a sound's stamp is its
//! onset's ROS time. A recording (tests, the CLI) is heard on a ROS timeline from 0.

pub mod clock;
pub mod config;
pub mod ears;
pub mod eval;
pub mod gcc;
pub mod geometry;
pub mod hearing;
pub mod motors;
pub mod synth;

pub use clock::BlockClock;
pub use config::{HearingConfig, HearingFile, Refine, WhileMoving};
pub use ears::{EarInput, EarRefusal, Ears, Heard, LevelReport};
pub use geometry::{MicArray, BLOCK_LEN, BLOCK_SAMPLES, BLOCK_SECONDS, SAMPLE_RATE};
pub use hearing::{Event, Hearing, Input, Refusal, Sound, Stats};
pub use motors::{MotorRefusal, MotorState, MotorThresholds, Motors};
pub use synth::{Motion, MotorNoise, RobotPose, Source, Synth, SynthConfig};
