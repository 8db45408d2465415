//! The engagement_learner node's interface: its parameter struct and the topics it uses.

use miro_rl_core::config::{check_range, join, ConfigError, Validate};
use miro_rl_core::engagement::EngagementConfig;
use miro_rl_core::freshness::Thresholds;
use miro_rl_core::vocab::Feed;
use serde::{Deserialize, Serialize};

use super::{topics, Dir, NodeDoc, TopicDoc};

/// The node's private params (`~`), read whole by `common::node_params`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    /// The robot's name (empty: `$MIRO_ROBOT_NAME`, else `miro`).
    pub robot: String,
    /// Where the tables are kept (empty: `$ROS_HOME/miro_rl/<robot>`).
    pub data_dir: String,
    /// Seed of the action choices, a whole number from 0.
    pub seed: i64,
    /// The engagement level's config (config/engagement.yaml's `engagement:` section).
    pub engagement: EngagementConfig,
    /// Seconds between saves (monotonic clock; 0: only on shutdown).
    pub save_period: f64,
    /// Status messages per second of ROS time, [0.1, 50].
    pub status_rate: f64,
    /// Seconds of ROS time an input waits so that inputs from the three topics are taken in
    /// stamp order, [0, 5].
    pub reorder_window: f64,
    /// Seconds without a motion state before it is warned about (the bridge is gone).
    pub motion_state_stale_after: f64,
}

impl Default for Params {
    fn default() -> Self {
        Params {
            robot: String::new(),
            data_dir: String::new(),
            seed: 0,
            engagement: EngagementConfig::default(),
            save_period: 60.0,
            status_rate: 1.0,
            reorder_window: 0.1,
            motion_state_stale_after: 2.0,
        }
    }
}

impl Params {
    /// The inputs' ages: `person` goes stale after the learner's `person_timeout`, the energy
    /// decision (latched, sent on change) has an age only.
    pub fn thresholds(&self) -> Thresholds<Feed> {
        Thresholds(vec![
            (Feed::Person, Some(self.engagement.person_timeout)),
            (Feed::EnergyDecision, None),
            (Feed::MotionState, Some(self.motion_state_stale_after)),
        ])
    }

    /// The seed, once validated.
    pub fn seed(&self) -> u64 {
        self.seed.max(0) as u64
    }
}

impl Validate for Params {
    fn validate(&self, p: &str) -> Result<(), ConfigError> {
        if self.seed < 0 {
            let problem = format!("{} is negative; a seed is a whole number from 0", self.seed);
            return Err(ConfigError::new(join(p, "seed"), problem));
        }
        self.engagement.validate(&join(p, "engagement"))?;
        check_range(p, "save_period", self.save_period, 0.0, 1e9, false)?;
        check_range(p, "status_rate", self.status_rate, 0.1, 50.0, false)?;
        check_range(p, "reorder_window", self.reorder_window, 0.0, 5.0, false)?;
        check_range(p, "motion_state_stale_after", self.motion_state_stale_after, 0.0, 3600.0, true)
    }
}

/// The node's interface, for the docs.
pub fn doc() -> NodeDoc {
    NodeDoc::new::<Params>(
        "engagement_learner",
        vec![
            TopicDoc::topic(Dir::Subscribes, &topics::PERSON),
            TopicDoc::topic(Dir::Subscribes, &topics::TOUCH),
            TopicDoc::topic(Dir::Subscribes, &topics::ENERGY_DECISION),
            TopicDoc::topic(Dir::Subscribes, &topics::MOTION_STATE),
            TopicDoc::topic(Dir::Publishes, &topics::ENGAGEMENT_ACTION),
            TopicDoc::topic(Dir::Publishes, &topics::ENGAGEMENT_STATUS),
            TopicDoc::topic(Dir::Serves, &topics::SAVE),
            TopicDoc::topic(Dir::Serves, &topics::RESET),
            TopicDoc::topic(Dir::Serves, &topics::FREEZE),
        ],
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_validate_and_refusals_name_the_key() {
        assert!(Params::default().validate("").is_ok());
        assert_eq!(Params::default().engagement.person_timeout, 5.0, "config/engagement.yaml's value");
        let bad = |f: fn(&mut Params), key: &str| {
            let mut p = Params::default();
            f(&mut p);
            assert_eq!(p.validate("").unwrap_err().key, key);
        };
        bad(|p| p.status_rate = 0.01, "status_rate");
        bad(|p| p.seed = -1, "seed");
        bad(|p| p.reorder_window = 6.0, "reorder_window");
        bad(|p| p.engagement.person_timeout = -2.0, "engagement.person_timeout");
    }

    #[test]
    fn the_doc_lists_the_topics_and_every_param() {
        let d = doc();
        assert_eq!(d.topics.len(), 9);
        assert!(d.params.iter().any(|(k, v)| k == "engagement/person_timeout" && v == "5.0"), "{:?}", d.params);
    }
}
