//! Every word that crosses a topic between the nodes, in one place: the learners' (defined in
//! `miro_rl_core::vocab`, re-exported here) and the robot's: touch kinds, behaviours, activities,
//! outcomes, safety events, the names of stale streams, the status report's events.
//! Each is a strum enum defined once (most next to the code that uses it, re-exported here),
//! with one parse (`FromStr`, or [`Vocab::parse_text`] for an error naming what was expected)
//! and one format (`label`, snake_case, equal to serde's). The messages in `msg/miro_rl_msgs`
//! carry the same words as constants; `miro_rl_nodes`'s vocab test checks both ways that they
//! agree.

use serde::{Deserialize, Serialize};
use strum::{EnumIter, EnumString, IntoStaticStr};

pub use miro_rl_core::vocab::{Camera, EnergyAction, EngageAction, Feed, Mode, MotionState, UnknownWord, Vocab, GUEST};

pub use crate::behaviour::Behaviour;
pub use crate::controller::{Activity, Failure, Success};
pub use crate::safety::{SafetyEvent, Stream};
pub use crate::touch::TouchEvent;

/// What kind of [`SafetyEvent`] happened: BehaviourStatus.safety_event.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, IntoStaticStr, EnumString, EnumIter)]
#[serde(rename_all = "snake_case")]
#[strum(serialize_all = "snake_case")]
pub enum SafetyKind {
    StaleCliff,
    StaleSonar,
    StaleOdometry,
    RecoveredCliff,
    RecoveredSonar,
    RecoveredOdometry,
    Cliff,
    CliffCleared,
    Obstacle,
    ObstacleCleared,
    MasterLost,
    MasterBack,
}

impl SafetyKind {
    pub fn label(self) -> &'static str {
        self.into()
    }
}

impl SafetyEvent {
    pub fn kind(&self) -> SafetyKind {
        match self {
            SafetyEvent::Stale { stream: Stream::Cliff, .. } => SafetyKind::StaleCliff,
            SafetyEvent::Stale { stream: Stream::Sonar, .. } => SafetyKind::StaleSonar,
            SafetyEvent::Stale { stream: Stream::Odometry, .. } => SafetyKind::StaleOdometry,
            SafetyEvent::Recovered { stream: Stream::Cliff } => SafetyKind::RecoveredCliff,
            SafetyEvent::Recovered { stream: Stream::Sonar } => SafetyKind::RecoveredSonar,
            SafetyEvent::Recovered { stream: Stream::Odometry } => SafetyKind::RecoveredOdometry,
            SafetyEvent::Cliff { .. } => SafetyKind::Cliff,
            SafetyEvent::CliffCleared => SafetyKind::CliffCleared,
            SafetyEvent::Obstacle { .. } => SafetyKind::Obstacle,
            SafetyEvent::ObstacleCleared => SafetyKind::ObstacleCleared,
            SafetyEvent::MasterLost { .. } => SafetyKind::MasterLost,
            SafetyEvent::MasterBack => SafetyKind::MasterBack,
        }
    }

    /// `stale_cliff`, `recovered_sonar`, `cliff`, `obstacle_cleared`, `master_lost`, ...
    pub fn label(&self) -> &'static str {
        self.kind().label()
    }
}

/// What is stale or missing for the bridge's safety: BehaviourStatus.stale. A sensor
/// [`Stream`], or the ROS master.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, IntoStaticStr, EnumString, EnumIter)]
#[serde(rename_all = "snake_case")]
#[strum(serialize_all = "snake_case")]
pub enum SafetyStale {
    Cliff,
    Sonar,
    Odometry,
    Master,
}

impl SafetyStale {
    pub fn label(self) -> &'static str {
        self.into()
    }
}

impl From<Stream> for SafetyStale {
    fn from(s: Stream) -> Self {
        match s {
            Stream::Cliff => SafetyStale::Cliff,
            Stream::Sonar => SafetyStale::Sonar,
            Stream::Odometry => SafetyStale::Odometry,
        }
    }
}

/// What a BehaviourStatus reports (its `event`): a change of activity, an outcome, a safety
/// event, a refused input, or the periodic status.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, IntoStaticStr, EnumString, EnumIter)]
#[serde(rename_all = "snake_case")]
#[strum(serialize_all = "snake_case")]
pub enum StatusEvent {
    Activity,
    Outcome,
    Safety,
    Rejected,
    Status,
}

impl StatusEvent {
    pub fn label(self) -> &'static str {
        self.into()
    }
}

miro_rl_core::vocab!(Behaviour, "behaviour");
miro_rl_core::vocab!(Activity, "activity");
miro_rl_core::vocab!(Success, "success outcome");
miro_rl_core::vocab!(Failure, "failure outcome");
miro_rl_core::vocab!(Stream, "sensor stream");
miro_rl_core::vocab!(TouchEvent, "touch kind");
miro_rl_core::vocab!(SafetyKind, "safety event");
miro_rl_core::vocab!(SafetyStale, "stale stream");
miro_rl_core::vocab!(StatusEvent, "status event");

#[cfg(test)]
mod tests {
    use strum::IntoEnumIterator;

    use super::*;

    fn round_trip<T: Vocab + Serialize>() {
        for v in T::iter() {
            assert_eq!(serde_yaml::to_string(&v).unwrap().trim(), v.text(), "{v:?}");
            assert_eq!(T::parse_text(v.text()), Ok(v));
        }
        assert!(T::parse_text("").is_err() && T::parse_text("nothing_at_all").is_err());
    }

    #[test]
    fn every_robot_vocabulary_parses_its_labels_and_matches_serde() {
        round_trip::<Behaviour>();
        round_trip::<Activity>();
        round_trip::<Success>();
        round_trip::<Failure>();
        round_trip::<Stream>();
        round_trip::<TouchEvent>();
        round_trip::<SafetyKind>();
        round_trip::<SafetyStale>();
        round_trip::<StatusEvent>();
    }

    #[test]
    fn labels_keep_their_spelling() {
        assert!(Behaviour::iter().eq(Behaviour::ALL));
        assert_eq!(Behaviour::GoToDock.label(), "go_to_dock");
        assert_eq!(Behaviour::from_label("respond_to_sound"), Some(Behaviour::RespondToSound));
        assert_eq!(Behaviour::from_label("Docked"), None);
        assert_eq!(Behaviour::Docked.energy_mode(), Mode::Charging);
        assert_eq!(Behaviour::GoToDock.energy_mode(), Mode::Playing);
        // The behaviours the engagement actions start share the actions' words.
        for a in EngageAction::ALL {
            assert!(Behaviour::parse_text(a.label()).is_ok(), "{a:?}");
        }
        assert_eq!(Behaviour::parse_text(EnergyAction::GoToDock.label()), Ok(Behaviour::GoToDock));
        assert_eq!(Behaviour::parse_text(EnergyAction::Play.label()), Ok(Behaviour::Play));
    }

    #[test]
    fn safety_event_labels() {
        let e = |s: SafetyEvent| s.label();
        assert_eq!(e(SafetyEvent::Stale { stream: Stream::Cliff, age: None }), "stale_cliff");
        assert_eq!(e(SafetyEvent::Recovered { stream: Stream::Odometry }), "recovered_odometry");
        assert_eq!(e(SafetyEvent::Obstacle { range: 0.1 }), "obstacle");
        assert_eq!(e(SafetyEvent::MasterLost { age: 2.0 }), "master_lost");
        for s in Stream::iter() {
            let stale = SafetyEvent::Stale { stream: s, age: Some(1.0) }.label();
            assert_eq!(stale, format!("stale_{}", s.label()));
            assert_eq!(SafetyEvent::Recovered { stream: s }.label(), format!("recovered_{}", s.label()));
            assert_eq!(SafetyStale::from(s).label(), s.label());
        }
    }

    #[test]
    fn outcomes_are_distinct_words() {
        for s in Success::iter() {
            assert!(Failure::parse_text(s.into()).is_err(), "{s:?}");
        }
    }
}
