//! What miro_rl knows of the MiRo-E robot, without ROS.
//!
//! - [`limits`]: command limits, array layouts, sane battery readings.
//! - [`touch`]: touch bitmasks to head pats, body pats and the end signal (a back stroke).
//! - [`behaviour`]: each behaviour as a control frame; driving to the dock on odometry.
//! - [`world`]: the mock robot's body, battery and scripted users.

pub mod behaviour;
pub mod limits;
pub mod touch;
pub mod world;
