//! How the energy level runs on the robot: battery_learner's private params of these names.

use serde::{Deserialize, Serialize};

use crate::config::{check_range, ConfigError, Validate};

/// How the energy level runs on the robot (battery_learner's private params of these names).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OnlineConfig {
    /// Keep Q-learning from what happens on the robot; off, the table is only read.
    pub learn_online: bool,
    /// Exploration rate while learning online, [0, 1] (0: greedy).
    pub online_epsilon: f64,
    /// Weight of a new reading in the voltage filter, (0, 1] (1: no filtering).
    pub voltage_smoothing: f64,
    /// Volts the filtered voltage must pass a level boundary by before the level changes, [0, 1].
    pub voltage_hysteresis: f64,
}

impl Default for OnlineConfig {
    fn default() -> Self {
        OnlineConfig { learn_online: false, online_epsilon: 0.05, voltage_smoothing: 0.2, voltage_hysteresis: 0.02 }
    }
}

impl Validate for OnlineConfig {
    fn validate(&self, p: &str) -> Result<(), ConfigError> {
        check_range(p, "online_epsilon", self.online_epsilon, 0.0, 1.0, false)?;
        check_range(p, "voltage_smoothing", self.voltage_smoothing, 0.0, 1.0, true)?;
        check_range(p, "voltage_hysteresis", self.voltage_hysteresis, 0.0, 1.0, false)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn config_is_checked() {
        assert_eq!(OnlineConfig::default().validate(""), Ok(()));
        let bad = [
            (OnlineConfig { online_epsilon: 1.5, ..Default::default() }, "online_epsilon"),
            (OnlineConfig { online_epsilon: f64::NAN, ..Default::default() }, "online_epsilon"),
            (OnlineConfig { voltage_smoothing: 0.0, ..Default::default() }, "voltage_smoothing"),
            (OnlineConfig { voltage_hysteresis: -0.1, ..Default::default() }, "voltage_hysteresis"),
        ];
        for (cfg, key) in bad {
            assert_eq!(cfg.validate("").unwrap_err().key, key, "{cfg:?}");
        }
    }
}
