//! `config/energy.yaml`: the learning parameters, the simulated environment and the voltage map.

use serde::{Deserialize, Serialize};

use super::MAX_LEVEL;
use crate::config::{check_range, join, ConfigError, Validate};

/// Q-learning hyper-parameters; the defaults are the paper's.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LearningParams {
    pub learning_rate: f64,
    pub discount: f64,
    pub initial_epsilon: f64,
    pub epsilon_decay: f64,
    pub max_steps: u32,
    pub episodes: u32,
}

impl Default for LearningParams {
    fn default() -> Self {
        LearningParams {
            learning_rate: 0.1,
            discount: 0.9,
            initial_epsilon: 0.3,
            epsilon_decay: 0.99,
            max_steps: 500,
            episodes: 200,
        }
    }
}

impl Validate for LearningParams {
    fn validate(&self, p: &str) -> Result<(), ConfigError> {
        check_range(p, "learning_rate", self.learning_rate, 0.0, 1.0, true)?;
        check_range(p, "discount", self.discount, 0.0, 1.0, false)?;
        check_range(p, "initial_epsilon", self.initial_epsilon, 0.0, 1.0, false)?;
        check_range(p, "epsilon_decay", self.epsilon_decay, 0.0, 1.0, true)?;
        if self.max_steps == 0 {
            return Err(ConfigError::new(join(p, "max_steps"), "must be at least 1"));
        }
        if self.episodes == 0 {
            return Err(ConfigError::new(join(p, "episodes"), "must be at least 1"));
        }
        Ok(())
    }
}

/// The simulated environment. Rewards are the paper's; the paper is silent on how fast playing
/// drains the battery and how fast the dock refills it, so those two are ours (see README).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EnvironmentParams {
    /// Reward for choosing play (paper: +100).
    pub play_reward: f64,
    /// Reward for choosing go to dock (paper: -100).
    pub dock_reward: f64,
    /// On depletion the reward is `-depletion_penalty_per_step x steps since the robot last left
    /// the dock` (paper: 100).
    pub depletion_penalty_per_step: f64,
    /// Probability that one play step drops the battery by one level (ours: 0.2, so a level
    /// lasts 5 steps on average and a full pack about 30).
    pub drain_probability: f64,
    /// Levels one step at the dock restores, capped at 6 (ours: 2).
    pub charge_levels_per_step: u8,
}

impl Default for EnvironmentParams {
    fn default() -> Self {
        EnvironmentParams {
            play_reward: 100.0,
            dock_reward: -100.0,
            depletion_penalty_per_step: 100.0,
            drain_probability: 0.2,
            charge_levels_per_step: 2,
        }
    }
}

impl Validate for EnvironmentParams {
    fn validate(&self, p: &str) -> Result<(), ConfigError> {
        // Bounded (as the engagement level's head_pat_reward) so that no valid config can train
        // a table out of the finite numbers.
        check_range(p, "play_reward", self.play_reward, -1e6, 1e6, false)?;
        check_range(p, "dock_reward", self.dock_reward, -1e6, 1e6, false)?;
        check_range(p, "depletion_penalty_per_step", self.depletion_penalty_per_step, 0.0, 1e6, false)?;
        check_range(p, "drain_probability", self.drain_probability, 0.0, 1.0, true)?;
        if !(1..=MAX_LEVEL).contains(&self.charge_levels_per_step) {
            return Err(ConfigError::new(
                join(p, "charge_levels_per_step"),
                format!("{} is outside [1, {MAX_LEVEL}]", self.charge_levels_per_step),
            ));
        }
        Ok(())
    }
}

/// Maps a battery voltage to a level: `level_min_voltage[i]` is the lowest voltage of level
/// `i + 1`; below the first entry is level 0. The defaults suit MiRo-E's 4.8 V (4-cell NiMH)
/// pack: level 6 from 5.2 V (a fresh charge reads 5.2-5.6 V), 0.2 V a level, level 1 from
/// 4.2 V (1.05 V a cell, the usual NiMH cut-off). The boundary between levels 1 and 2, where the
/// paper's Q-values invert, is then 4.4 V, the paper's threshold.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VoltageMap {
    pub level_min_voltage: Vec<f64>,
}

impl Default for VoltageMap {
    fn default() -> Self {
        VoltageMap { level_min_voltage: vec![4.2, 4.4, 4.6, 4.8, 5.0, 5.2] }
    }
}

impl Validate for VoltageMap {
    fn validate(&self, p: &str) -> Result<(), ConfigError> {
        let key = join(p, "level_min_voltage");
        let v = &self.level_min_voltage;
        if v.len() != MAX_LEVEL as usize {
            return Err(ConfigError::new(
                key,
                format!("needs {MAX_LEVEL} voltages (the lowest voltage of levels 1..6), found {}", v.len()),
            ));
        }
        for (i, x) in v.iter().enumerate() {
            if !(x.is_finite() && *x > 0.0) {
                return Err(ConfigError::new(format!("{key}[{i}]"), format!("{x} is not a positive voltage")));
            }
            if i > 0 && *x <= v[i - 1] {
                return Err(ConfigError::new(
                    format!("{key}[{i}]"),
                    format!("voltages must rise strictly with the level: {x} follows {}", v[i - 1]),
                ));
            }
        }
        Ok(())
    }
}

impl VoltageMap {
    /// The battery level of a voltage (which the caller has checked is finite).
    pub fn level(&self, voltage: f64) -> u8 {
        self.level_min_voltage.iter().take_while(|b| voltage >= **b).count() as u8
    }

    /// The voltage below which the robot is at `level` or lower: the upper boundary of `level`.
    pub fn upper_boundary(&self, level: u8) -> Option<f64> {
        self.level_min_voltage.get(level as usize).copied()
    }
}

/// How the energy level acts on the robot (not in the simulation): the rules it keeps outside
/// the learning ([`crate::energy::Rule`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OnRobotParams {
    /// Once docked, the robot stays until the battery reaches this level (6: full); from there
    /// the table decides. 1..=6 (at level 0 the robot always goes and charges).
    pub charge_until: u8,
}

impl Default for OnRobotParams {
    fn default() -> Self {
        OnRobotParams { charge_until: MAX_LEVEL }
    }
}

impl Validate for OnRobotParams {
    fn validate(&self, p: &str) -> Result<(), ConfigError> {
        if !(1..=MAX_LEVEL).contains(&self.charge_until) {
            return Err(ConfigError::new(
                join(p, "charge_until"),
                format!("{} is outside [1, {MAX_LEVEL}]", self.charge_until),
            ));
        }
        Ok(())
    }
}

/// `config/energy.yaml`: everything the energy level is configured by.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EnergyConfig {
    pub learning: LearningParams,
    pub environment: EnvironmentParams,
    pub voltage_map: VoltageMap,
    pub on_robot: OnRobotParams,
}

impl Validate for EnergyConfig {
    fn validate(&self, p: &str) -> Result<(), ConfigError> {
        self.learning.validate(&join(p, "learning"))?;
        self.environment.validate(&join(p, "environment"))?;
        self.voltage_map.validate(&join(p, "voltage_map"))?;
        self.on_robot.validate(&join(p, "on_robot"))
    }
}

impl EnergyConfig {
    /// The hyper-parameters a table records it was learned with.
    pub fn hyperparameters(&self) -> Vec<(String, f64)> {
        let l = &self.learning;
        let e = &self.environment;
        [
            ("learning_rate", l.learning_rate),
            ("discount", l.discount),
            ("initial_epsilon", l.initial_epsilon),
            ("epsilon_decay", l.epsilon_decay),
            ("max_steps", l.max_steps as f64),
            ("episodes", l.episodes as f64),
            ("play_reward", e.play_reward),
            ("dock_reward", e.dock_reward),
            ("depletion_penalty_per_step", e.depletion_penalty_per_step),
            ("drain_probability", e.drain_probability),
            ("charge_levels_per_step", e.charge_levels_per_step as f64),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_string(), v))
        .collect()
    }
}

/// The whole of `config/energy.yaml`: the section under its top-level key `energy`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnergyFile {
    pub energy: EnergyConfig,
}

impl Validate for EnergyFile {
    fn validate(&self, p: &str) -> Result<(), ConfigError> {
        self.energy.validate(&join(p, "energy"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn voltage_map_levels_and_boundaries() {
        let m = VoltageMap::default();
        assert_eq!(m.level(3.0), 0);
        assert_eq!(m.level(4.2), 1);
        assert_eq!(m.level(4.39), 1);
        assert_eq!(m.level(4.4), 2);
        assert_eq!(m.level(5.6), 6);
        assert_eq!(m.upper_boundary(1), Some(4.4));
        assert_eq!(m.upper_boundary(6), None);
    }

    #[test]
    fn validation_names_keys() {
        let mut c = EnergyConfig::default();
        c.learning.learning_rate = -0.5;
        assert_eq!(c.validate("energy").unwrap_err().key, "energy.learning.learning_rate");
        let mut c = EnergyConfig::default();
        c.voltage_map.level_min_voltage[3] = 4.5;
        assert_eq!(c.validate("energy").unwrap_err().key, "energy.voltage_map.level_min_voltage[3]");
        let mut c = EnergyConfig::default();
        c.learning.discount = 1.5;
        assert_eq!(c.validate("energy").unwrap_err().key, "energy.learning.discount");
        for bad in [0, MAX_LEVEL + 1] {
            let mut c = EnergyConfig::default();
            c.on_robot.charge_until = bad;
            assert_eq!(c.validate("energy").unwrap_err().key, "energy.on_robot.charge_until", "{bad}");
        }
        assert_eq!(EnergyConfig::default().on_robot.charge_until, MAX_LEVEL, "charge to full by default");
    }
}
