//! What miro_rl knows of the MiRo-E robot, without ROS.
//!
//! - [`limits`]: command limits, array layouts, sane battery readings.
//! - [`touch`]: touch bitmasks to head pats, body pats and the end signal (a back stroke).
//! - [`behaviour`]: the behaviours, the control frame, the pose and the dock.
//! - [`percept`]: ball, face and sound percepts and the sensor readings the controller uses.
//! - [`safety`]: cliff, sonar and stale-stream gating applied last to every control frame.
//! - [`controller`]: the closed-loop behaviours (`handle` / `deadline` / `control`).
//! - [`arbiter`]: which behaviour runs, from the energy decision and the engagement actions.
//! - [`view`]: where the head cameras are and point; where the mock's person and ball lie in them.
//! - [`vocab`]: every word that crosses a topic (the core's, re-exported, and the robot's).
//! - [`sim`]: a tiny kinematic world that closes the controller's loop in tests and benches (and
//!   gives the mock robot, crate `miro_mock`, its cliff, sonar and ball readings).

pub mod arbiter;
pub mod behaviour;
pub mod controller;
pub mod limits;
pub mod percept;
pub mod safety;
pub mod sim;
pub mod touch;
pub mod view;
pub mod vocab;
