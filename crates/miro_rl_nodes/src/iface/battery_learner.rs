//! The battery_learner node's interface: its parameter struct and the topics it uses.

use miro_rl_core::config::{check_range, join, ConfigError, Validate};
use miro_rl_core::energy::{EnergyConfig, OnlineConfig};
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
    /// Where the table is kept (empty: `$ROS_HOME/miro_rl/<robot>`).
    pub data_dir: String,
    /// The table file (empty: `energy.yaml` in the data folder).
    pub table_file: String,
    /// Seed of the simulation training and of online exploration, a whole number from 0.
    pub seed: i64,
    /// The energy level's config (config/energy.yaml's `energy:` section).
    pub energy: EnergyConfig,
    pub learn_online: bool,
    pub online_epsilon: f64,
    pub voltage_smoothing: f64,
    pub voltage_hysteresis: f64,
    /// Seconds between saves of a table that learned (monotonic clock; 0: only on shutdown).
    pub save_period: f64,
    /// Status messages per second of ROS time, [0.1, 50].
    pub status_rate: f64,
    /// Seconds without a valid battery reading before the battery data is stale.
    pub battery_stale_after: f64,
    /// Seconds without a motion state before it is warned about.
    pub motion_state_stale_after: f64,
    /// Seconds of ROS time an input waits so that inputs from both topics are taken in stamp
    /// order, [0, 5].
    pub reorder_window: f64,
}

impl Default for Params {
    fn default() -> Self {
        let o = OnlineConfig::default();
        Params {
            robot: String::new(),
            data_dir: String::new(),
            table_file: String::new(),
            seed: 0,
            energy: EnergyConfig::default(),
            learn_online: o.learn_online,
            online_epsilon: o.online_epsilon,
            voltage_smoothing: o.voltage_smoothing,
            voltage_hysteresis: o.voltage_hysteresis,
            save_period: 60.0,
            status_rate: 1.0,
            battery_stale_after: 5.0,
            motion_state_stale_after: 2.0,
            reorder_window: 0.1,
        }
    }
}

impl Params {
    pub fn online(&self) -> OnlineConfig {
        OnlineConfig {
            learn_online: self.learn_online,
            online_epsilon: self.online_epsilon,
            voltage_smoothing: self.voltage_smoothing,
            voltage_hysteresis: self.voltage_hysteresis,
        }
    }

    pub fn thresholds(&self) -> Thresholds<Feed> {
        Thresholds(vec![
            (Feed::Battery, Some(self.battery_stale_after)),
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
        self.energy.validate(&join(p, "energy"))?;
        self.online().validate(p)?;
        check_range(p, "save_period", self.save_period, 0.0, 1e9, false)?;
        check_range(p, "status_rate", self.status_rate, 0.1, 50.0, false)?;
        self.thresholds().validate(p)?;
        check_range(p, "reorder_window", self.reorder_window, 0.0, 5.0, false)
    }
}

/// The node's interface, for the docs.
pub fn doc() -> NodeDoc {
    NodeDoc::new::<Params>(
        "battery_learner",
        vec![
            TopicDoc::topic(Dir::Subscribes, &topics::BATTERY_VOLTAGE),
            TopicDoc::topic(Dir::Subscribes, &topics::MOTION_STATE),
            TopicDoc::topic(Dir::Publishes, &topics::ENERGY_DECISION),
            TopicDoc::topic(Dir::Publishes, &topics::ENERGY_STATUS),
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
        let bad = |f: fn(&mut Params), key: &str| {
            let mut p = Params::default();
            f(&mut p);
            assert_eq!(p.validate("").unwrap_err().key, key);
        };
        bad(|p| p.status_rate = 100.0, "status_rate");
        bad(|p| p.status_rate = 0.0, "status_rate");
        bad(|p| p.seed = -3, "seed");
        bad(|p| p.online_epsilon = 1.5, "online_epsilon");
        bad(|p| p.reorder_window = f64::NAN, "reorder_window");
        bad(|p| p.battery_stale_after = 0.0, "battery_stale_after");
        bad(|p| p.energy.learning.discount = 2.0, "energy.learning.discount");
    }

    #[test]
    fn the_doc_lists_the_topics_and_every_param() {
        let d = doc();
        assert_eq!(d.topics.len(), 7);
        assert!(d.params.iter().any(|(k, v)| k == "status_rate" && v == "1.0"), "{:?}", d.params);
        assert!(d.params.iter().any(|(k, _)| k == "energy/learning/discount"));
    }
}
