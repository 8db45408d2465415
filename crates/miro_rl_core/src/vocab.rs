//! The learners' vocabulary: every word of theirs that crosses a topic between the nodes (energy
//! actions and modes, motion states, engagement actions, the guest id, the names of the inputs a
//! node watches the age of). Each is defined once, here, with one parse (`FromStr`, strum) and one
//! format (`label`, the snake_case form, equal to serde's); the robot's words (touch kinds,
//! behaviours, activities, outcomes, safety events) are in `miro_e::vocab`, which re-exports these.
//! The messages in `msg/miro_rl_msgs` carry the same words as constants, and a test in
//! `miro_rl_nodes` checks both ways that they agree.

use std::fmt::Debug;
use std::str::FromStr;

use serde::{Deserialize, Serialize};
use strum::{Display, EnumIter, EnumString, IntoEnumIterator, IntoStaticStr};

/// A closed set of words that crosses a topic: its labels, its parse with a clear error.
pub trait Vocab: Copy + Eq + Debug + IntoEnumIterator + Into<&'static str> + FromStr + 'static {
    /// What a word of this vocabulary names, for error messages ("energy action").
    const WHAT: &'static str;

    /// The wire form.
    fn text(self) -> &'static str {
        self.into()
    }

    /// The word `s` names, or an error saying what was expected.
    fn parse_text(s: &str) -> Result<Self, UnknownWord> {
        s.parse().map_err(|_| UnknownWord { what: Self::WHAT, word: s.to_string(), expected: Self::expected() })
    }

    /// Every word, in declaration order.
    fn all() -> Vec<Self> {
        Self::iter().collect()
    }

    /// Every label, comma separated.
    fn expected() -> String {
        Self::iter().map(|v| v.text()).collect::<Vec<_>>().join(", ")
    }
}

/// A word that is not in its vocabulary.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown {what} {word:?} (expected one of {expected})")]
pub struct UnknownWord {
    pub what: &'static str,
    pub word: String,
    pub expected: String,
}

/// Implements [`Vocab`] for a strum enum (`EnumString`, `IntoStaticStr`, `EnumIter`).
#[macro_export]
macro_rules! vocab {
    ($t:ty, $what:expr) => {
        impl $crate::vocab::Vocab for $t {
            const WHAT: &'static str = $what;
        }
    };
}

/// The id of the shared table used for unregistered people (`UnknownPerson::Guest`), and the
/// recogniser's word for a face that matches no one enrolled (`Person.GUEST`, `Face.GUEST`).
pub const GUEST: &str = "_guest";

/// Playing or at the dock. Its snake_case label is the wire and file form.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, EnumString, IntoStaticStr, Display, EnumIter,
)]
#[serde(rename_all = "snake_case")]
#[strum(serialize_all = "snake_case")]
pub enum Mode {
    Playing = 0,
    Charging = 1,
}

impl Mode {
    pub const ALL: [Mode; 2] = [Mode::Playing, Mode::Charging];

    pub fn label(self) -> &'static str {
        self.into()
    }
}

/// The energy level's decision.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, EnumString, IntoStaticStr, Display, EnumIter,
)]
#[serde(rename_all = "snake_case")]
#[strum(serialize_all = "snake_case")]
pub enum EnergyAction {
    Play = 0,
    GoToDock = 1,
}

impl EnergyAction {
    pub const ALL: [EnergyAction; 2] = [EnergyAction::Play, EnergyAction::GoToDock];

    pub fn from_index(i: usize) -> Self {
        Self::ALL[i]
    }

    pub fn label(self) -> &'static str {
        self.into()
    }
}

/// What the robot is doing, as the engagement level sees it: the state of its Q-table.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    PartialOrd,
    Ord,
    Hash,
    Serialize,
    Deserialize,
    EnumString,
    IntoStaticStr,
    Display,
    EnumIter,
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

/// The engagement level's actions.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    PartialOrd,
    Ord,
    Hash,
    Serialize,
    Deserialize,
    EnumString,
    IntoStaticStr,
    Display,
    EnumIter,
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

/// An input stream a node watches the age of ([`crate::freshness::Freshness`]). Its label is
/// the name in a status message's `stale` list.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, EnumString, IntoStaticStr, Display, EnumIter,
)]
#[serde(rename_all = "snake_case")]
#[strum(serialize_all = "snake_case")]
pub enum Feed {
    /// `battery_voltage`, for the battery learner.
    Battery,
    /// `motion_state`, from the bridge.
    MotionState,
    /// `energy/decision`, from the battery learner (latched, sent on change only).
    EnergyDecision,
    /// `person`, from the vision node (only while someone is in view).
    Person,
    /// `engagement/action`, from the engagement learner (one per action).
    EngagementAction,
    /// `faces`, `ball`: from the vision node, one per processed frame.
    Faces,
    Ball,
    /// `sound`: from the hearing node, one per onset.
    Sound,
}

impl Feed {
    pub fn label(self) -> &'static str {
        self.into()
    }
}

/// MiRo-E's two eye cameras (`Ball.camera`, `Faces.camera`).
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    PartialOrd,
    Ord,
    Hash,
    Serialize,
    Deserialize,
    EnumString,
    IntoStaticStr,
    Display,
    EnumIter,
)]
#[serde(rename_all = "snake_case")]
#[strum(serialize_all = "snake_case")]
pub enum Camera {
    Left,
    Right,
}

impl Camera {
    pub const ALL: [Camera; 2] = [Camera::Left, Camera::Right];
    /// Half of each camera's horizontal field of view, radians (60.6 degrees: the spec's, and
    /// the MDK's `camera_model.py`). The one place this figure is written.
    pub const HALF_FOV_H: f64 = 60.6 * std::f64::consts::PI / 180.0;

    pub fn label(self) -> &'static str {
        self.into()
    }

    /// The camera's optical frame in MiRo-E's TF tree: the `frame_id` of its images and percepts.
    pub fn optical_frame(self) -> &'static str {
        match self {
            Camera::Left => "head_caml_optical",
            Camera::Right => "head_camr_optical",
        }
    }
}

vocab!(Camera, "camera");
vocab!(Mode, "energy mode");
vocab!(EnergyAction, "energy action");
vocab!(MotionState, "motion state");
vocab!(EngageAction, "engagement action");
vocab!(Feed, "input");

#[cfg(test)]
mod tests {
    use super::*;

    fn labels_are_serde_and_parse<T: Vocab + Serialize>() {
        for v in T::iter() {
            assert_eq!(serde_yaml::to_string(&v).unwrap().trim(), v.text(), "{v:?}");
            assert_eq!(T::parse_text(v.text()).unwrap(), v);
            assert!(T::parse_text(&v.text().to_uppercase()).is_err());
        }
        let e = T::parse_text("sleep").unwrap_err();
        assert_eq!(e.what, T::WHAT);
        assert!(e.to_string().contains("\"sleep\"") && e.to_string().contains(&T::expected()), "{e}");
    }

    #[test]
    fn every_vocabulary_parses_its_own_labels_and_nothing_else() {
        labels_are_serde_and_parse::<Mode>();
        labels_are_serde_and_parse::<EnergyAction>();
        labels_are_serde_and_parse::<MotionState>();
        labels_are_serde_and_parse::<EngageAction>();
        labels_are_serde_and_parse::<Feed>();
    }

    #[test]
    fn all_arrays_are_the_iteration_order() {
        assert!(Mode::iter().eq(Mode::ALL));
        assert!(EnergyAction::iter().eq(EnergyAction::ALL));
        assert!(MotionState::iter().eq(MotionState::ALL));
        assert!(EngageAction::iter().eq(EngageAction::ALL));
        assert_eq!(EnergyAction::expected(), "play, go_to_dock");
        assert_eq!(Feed::EnergyDecision.label(), "energy_decision");
        for (i, s) in MotionState::ALL.iter().enumerate() {
            assert_eq!(*s as usize, i);
        }
        for (i, a) in EngageAction::ALL.iter().enumerate() {
            assert_eq!(*a as usize, i);
        }
    }

    #[test]
    fn the_guest_is_not_a_person_id() {
        assert!(crate::engagement::validate_person_id(GUEST).is_err());
    }
}
