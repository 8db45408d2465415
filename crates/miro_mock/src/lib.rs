//! The mock MiRo-E, without ROS, files or clocks: what the `mock_miro` node simulates, sans-IO.
//! Time comes in as an argument: the body, the battery and the users run on the node's wall
//! clock ([`WallTime`](miro_rl_core::time::WallTime)); the sensor readings' stamps are ROS time.
//!
//! - [`world`]: the body that follows velocity commands on odometry, the battery that drains
//!   while it moves and recovers at the dock, and the scripted users (personas).
//! - [`room`]: the world round the body: table edges, walls, obstacles, a ball and sound sources
//!   (cliff and sonar readings from `miro_e::sim`'s geometry).
//! - [`controls`]: the control topics and test hooks the mock takes, checked as the MiRo
//!   simulator checks them ([`Refusal`] for what it refuses).
//! - [`mock`]: the whole mock ([`Mock`]): controls in, one [`Frame`] of sensor readings per tick
//!   out, and the `mock/summary` line.
//! - [`ticks`]: which of the slower streams (persons, ball percepts, the summary) a tick carries.
//! - [`mics`]: the microphones: 40 blocks a second of what MiRo-E's four microphones would hear.

pub mod controls;
pub mod mics;
pub mod mock;
pub mod room;
pub mod ticks;
pub mod world;

pub use controls::{Paused, Refusal};
pub use mics::{MicState, Mics};
pub use mock::{Frame, Mock, FLAG_LOW_BATTERY, FLAG_SIMULATOR, LOW_BATTERY_VOLTAGE};
pub use room::{Room, RoomConfig, SoundKind, SoundSource};
pub use ticks::{Due, Ticks};
pub use world::{BatteryModel, Body, Touches, UserSchedule, Users};
