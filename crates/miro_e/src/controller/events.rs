//! What the controller is told ([`Input`]) and what it answers ([`Event`]): what the robot is
//! doing ([`Activity`]) and how a behaviour ended ([`Outcome`]).

use miro_rl_core::engagement::MotionState;
use serde::{Deserialize, Serialize};
use strum::{EnumIter, EnumString, IntoStaticStr};

use crate::behaviour::Behaviour;
use crate::percept::{
    BadInput, BallPercept, CliffReading, FacePercept, JointReading, OdomReading, SonarReading, SoundPercept,
};
use crate::safety::SafetyEvent;

/// What the controller is told.
#[derive(Debug, Clone, PartialEq)]
pub enum Input {
    /// Start (or restart) a behaviour.
    SetBehaviour(Behaviour),
    Ball(BallPercept),
    Face(FacePercept),
    Sound(SoundPercept),
    Odom(OdomReading),
    Joints(JointReading),
    Cliff(CliffReading),
    Sonar(SonarReading),
    /// One poll of the ROS master: whether it answered ([`crate::safety::Safety::master`]).
    Master(bool),
    /// Nothing arrived; time passed.
    Tick,
}

/// What the robot is actually doing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, IntoStaticStr, EnumString, EnumIter)]
#[serde(rename_all = "snake_case")]
#[strum(serialize_all = "snake_case")]
pub enum Activity {
    Idle,
    Playing,
    /// Track ball, no ball in sight: scanning with the head, then turning.
    SearchingBall,
    /// A ball is in sight and being centred, approached or followed.
    TrackingBall,
    /// Respond to sound, nothing heard yet.
    Listening,
    OrientingToSound,
    FacingSound,
    /// Detect face, no face in sight.
    ScanningForFace,
    HoldingFace,
    GoingToDock,
    /// Backing off, turning or skirting round something on the way to the dock.
    AvoidingObstacle,
    Docked,
}

impl Activity {
    pub fn label(self) -> &'static str {
        self.into()
    }

    /// The learners' motion state for this activity (see the module docs for the rule).
    pub fn motion(self) -> MotionState {
        match self {
            Activity::TrackingBall => MotionState::TrackingBall,
            Activity::OrientingToSound | Activity::FacingSound => MotionState::RespondingToSound,
            Activity::HoldingFace => MotionState::DetectingFace,
            _ => MotionState::Inactive,
        }
    }
}

/// A behaviour did what it is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, IntoStaticStr, EnumString, EnumIter)]
#[serde(rename_all = "snake_case")]
#[strum(serialize_all = "snake_case")]
pub enum Success {
    /// Centred and at the approach distance.
    BallReached,
    /// The body faces the last sound.
    FacedSound,
    /// A face held centred for the hold time.
    FaceHeld,
    DockReached,
}

/// A behaviour could not do what it is for (it goes on trying).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, IntoStaticStr, EnumString, EnumIter)]
#[serde(rename_all = "snake_case")]
#[strum(serialize_all = "snake_case")]
pub enum Failure {
    /// No ball seen since the behaviour started, for `report_lost_after`.
    BallNotFound,
    /// The ball was seen, then not for `lost_after + report_lost_after`.
    BallLost,
    FaceNotFound,
    FaceLost,
    /// `max_retries` blocks on the way to the dock.
    DockBlocked,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum OutcomeResult {
    Success(Success),
    Failure(Failure),
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Outcome {
    pub behaviour: Behaviour,
    pub result: OutcomeResult,
}

impl Outcome {
    pub fn is_success(&self) -> bool {
        matches!(self.result, OutcomeResult::Success(_))
    }

    /// `ball_reached`, `ball_lost`, ...
    pub fn label(&self) -> &'static str {
        match self.result {
            OutcomeResult::Success(s) => s.into(),
            OutcomeResult::Failure(f) => f.into(),
        }
    }
}

/// What the controller answers.
#[derive(Debug, Clone, PartialEq)]
pub enum Event {
    /// What the robot is doing changed (or a behaviour started).
    Activity {
        behaviour: Behaviour,
        activity: Activity,
        motion: MotionState,
    },
    Outcome(Outcome),
    Safety(SafetyEvent),
    /// A percept or reading was refused; nothing else changed.
    Rejected(BadInput),
}
