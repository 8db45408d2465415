//! The engagement level (paper Sec. 4.2): softmax Q-learning keyed by the recognised person and
//! the robot's motion state, actions track a ball / respond to sound / detect a face.
//!
//! [`EngagementLearner`] is a state machine. The caller feeds it [`Input`]s with the time they
//! happened (seconds on any monotonic clock) and an RNG; it answers with [`Event`]s, and says by
//! [`EngagementLearner::deadline`] when it next wants to be woken. It never reads a clock
//! itself, so the ROS node, the CLI simulation and the tests drive the same code.
//!
//! - [`config`]: `config/engagement.yaml`, and what happens with faces nobody registered.
//! - [`person`]: person ids and what the robot has learned about one person.
//! - [`learner`]: the state machine.

pub mod config;
pub mod learner;
pub mod person;
#[cfg(test)]
mod tests;

use serde::{Deserialize, Serialize};
use strum::{Display, EnumString, IntoStaticStr};

pub use config::{EngagementConfig, EngagementFile, UnknownPerson, GUEST};
pub use learner::{EndReason, EngagementLearner, Episode, Event, Input};
pub use person::{validate_person_id, PersonIdError, PersonModel};

/// What the robot is doing, as the engagement level sees it: the state of its Q-table.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize, EnumString, IntoStaticStr, Display,
)]
#[serde(rename_all = "snake_case")]
#[strum(serialize_all = "snake_case")]
pub enum MotionState {
    Inactive = 0,
    TrackingBall = 1,
    RespondingToSound = 2,
    DetectingFace = 3,
}

impl MotionState {
    pub const ALL: [MotionState; 4] =
        [MotionState::Inactive, MotionState::TrackingBall, MotionState::RespondingToSound, MotionState::DetectingFace];

    pub fn from_index(i: usize) -> Option<Self> {
        Self::ALL.get(i).copied()
    }

    pub fn label(self) -> &'static str {
        self.into()
    }
}

#[derive(
    Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize, EnumString, IntoStaticStr, Display,
)]
#[serde(rename_all = "snake_case")]
#[strum(serialize_all = "snake_case")]
pub enum EngageAction {
    TrackBall = 0,
    RespondToSound = 1,
    DetectFace = 2,
}

impl EngageAction {
    pub const ALL: [EngageAction; 3] =
        [EngageAction::TrackBall, EngageAction::RespondToSound, EngageAction::DetectFace];

    pub fn from_index(i: usize) -> Option<Self> {
        Self::ALL.get(i).copied()
    }

    pub fn label(self) -> &'static str {
        self.into()
    }

    /// The motion state the robot is in while (and after) carrying out this action.
    pub fn motion(self) -> MotionState {
        match self {
            EngageAction::TrackBall => MotionState::TrackingBall,
            EngageAction::RespondToSound => MotionState::RespondingToSound,
            EngageAction::DetectFace => MotionState::DetectingFace,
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
