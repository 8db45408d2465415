//! The learning core of miro_rl. It knows nothing of ROS, clocks or files: callers pass in
//! time, randomness and text, and get back decisions, events and text.
//!
//! - [`qtable`]: a dense Q-table and the Q-learning update (paper Eq. 1).
//! - [`policy`]: epsilon-greedy and softmax selection (a stable form of Eq. 2).
//! - [`energy`]: the energy level: the simulated environment, training, the threshold, decisions.
//! - [`engagement`]: the engagement level: per-person softmax Q-learning driven by touch events.
//! - [`persona`]: synthetic users for the engagement level, and its simulation.
//! - [`table_file`]: the YAML form of a learned table.
//! - [`vocab`]: the learners' words that cross topics, with one parse and one format each.
//! - [`freshness`]: the age of every input a node depends on; stale, recovered.
//! - [`reorder`]: inputs from several topics in stamp order, merged with a learner's deadlines.
//! - [`config`]: config errors that name their key.
//! - [`error`]: how an error is printed with its causes.
//! - [`time`]: the two clocks, robot (ROS) time and wall time, as two types.

pub mod config;
pub mod energy;
pub mod engagement;
pub mod error;
pub mod freshness;
pub mod persona;
pub mod policy;
pub mod qtable;
pub mod reorder;
pub mod table_file;
pub mod time;
pub mod vocab;

pub use config::{ConfigError, Validate};
pub use qtable::QTable;
