//! The engagement level (paper Sec. 4.2): softmax Q-learning keyed by the recognised person and
//! the robot's motion state, actions track a ball / respond to sound / detect a face.
//!
//! [`EngagementLearner`] is a state machine. The caller feeds it [`Input`]s with the time they
//! happened (robot time, [`crate::time::RosTime`]: a replay of a trial gives the same times) and
//! an RNG; it answers with [`Event`]s, and says by
//! [`EngagementLearner::deadline`] when it next wants to be woken. It never reads a clock
//! itself, so the ROS node, the CLI simulation and the tests drive the same code.
//!
//! - [`config`]: `config/engagement.yaml`, and what happens with faces nobody registered.
//! - [`person`]: person ids and what the robot has learned about one person.
//! - [`learner`]: the state machine.

pub mod config;
pub mod learner;
pub mod node;
pub mod person;
#[cfg(test)]
mod tests;

/// The engagement level's words (defined in [`crate::vocab`]).
pub use crate::vocab::{EngageAction, MotionState};
pub use config::{EngagementConfig, EngagementFile, UnknownPerson, GUEST};
pub use learner::{EndReason, EngagementLearner, Episode, Event, Input, STRANGER_PREFIX};
pub use person::{validate_person_id, PersonIdError, PersonModel};

/// What an energy decision tells the engagement level: go to dock pauses it, play resumes it.
/// A decision whose action is not an [`crate::vocab::EnergyAction`] is refused by its parse
/// ([`crate::vocab::Vocab::parse_text`]) and never reaches the learner.
impl From<crate::vocab::EnergyAction> for Input {
    fn from(a: crate::vocab::EnergyAction) -> Input {
        match a {
            crate::vocab::EnergyAction::Play => Input::Resume,
            crate::vocab::EnergyAction::GoToDock => Input::Pause,
        }
    }
}

pub const N_STATES: usize = 4;
pub const N_ACTIONS: usize = 3;

pub fn state_labels() -> Vec<String> {
    MotionState::ALL.iter().map(|s| s.label().to_string()).collect()
}

pub fn action_labels() -> Vec<String> {
    EngageAction::ALL.iter().map(|a| a.label().to_string()).collect()
}
