//! `config/engagement.yaml`, and what happens with faces nobody registered.

use serde::{Deserialize, Serialize};

use super::person::validate_person_id;
use crate::config::{check_range, join, ConfigError, Validate};

/// What happens when the recognised face is not a registered person. (De)serialised as a plain
/// string, which every param source (YAML, the ROS parameter server) can carry. A *stranger* is
/// a face the recogniser matched to no one enrolled ([`GUEST`]); a named person without a table
/// (enrolled in the gallery but not in `persons`) is no stranger, and never learns into the
/// guest table.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, strum::EnumString, strum::IntoStaticStr)]
#[serde(try_from = "String", into = "&'static str")]
#[strum(serialize_all = "snake_case")]
pub enum UnknownPerson {
    /// A stranger engages the shared guest table ([`GUEST`]); a named person without a table
    /// gets a fresh one of their own. No registered person's table is touched by a stranger.
    Guest,
    /// Neither strangers nor named persons without a table are engaged.
    Ignore,
    /// Everyone gets a table of their own: a named person under their id, a stranger under the
    /// first free `stranger-<n>` (each episode with a stranger is a new one: the recogniser
    /// cannot tell strangers apart).
    Register,
}

impl TryFrom<String> for UnknownPerson {
    type Error = String;
    fn try_from(s: String) -> Result<Self, String> {
        s.parse().map_err(|_| format!("unknown_person {s:?} is not one of guest, ignore, register"))
    }
}

/// The id of the shared table used for unregistered people under [`UnknownPerson::Guest`].
pub use crate::vocab::GUEST;

/// `config/engagement.yaml`. Defaults are the paper's where it gives them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EngagementConfig {
    pub learning_rate: f64,
    pub discount: f64,
    pub initial_temperature: f64,
    /// A body pat multiplies the temperature by this.
    pub temperature_discount: f64,
    /// The temperature never falls below this (ours; the paper has no floor).
    pub min_temperature: f64,
    /// Reward for a head pat during or just after an action (paper: +10).
    pub head_pat_reward: f64,
    /// How long one action runs, seconds (ours).
    pub action_duration: f64,
    /// How long after an action a head pat still rewards it, seconds (ours).
    pub reward_window: f64,
    /// Learn from steps that got no head pat too (reward 0). The paper's routine (its Fig. 2)
    /// updates the Q-value only when the user gives a reward; that is the default.
    pub learn_unrewarded_steps: bool,
    pub unknown_person: UnknownPerson,
    /// Registered persons: each gets a table of their own at start.
    pub persons: Vec<String>,
    /// Seconds without seeing the episode's person before they count as gone (the episode ends).
    pub person_timeout: f64,
}

impl Default for EngagementConfig {
    fn default() -> Self {
        EngagementConfig {
            learning_rate: 0.5,
            discount: 0.9,
            initial_temperature: 100.0,
            temperature_discount: 0.9,
            min_temperature: 1.0,
            head_pat_reward: 10.0,
            action_duration: 4.0,
            reward_window: 1.5,
            learn_unrewarded_steps: false,
            unknown_person: UnknownPerson::Guest,
            persons: Vec::new(),
            // What config/engagement.yaml (and so every launch file) has always run with; the
            // code said 1 s, which only a config without the key got.
            person_timeout: 5.0,
        }
    }
}

impl Validate for EngagementConfig {
    fn validate(&self, p: &str) -> Result<(), ConfigError> {
        check_range(p, "learning_rate", self.learning_rate, 0.0, 1.0, true)?;
        check_range(p, "discount", self.discount, 0.0, 1.0, false)?;
        check_range(p, "initial_temperature", self.initial_temperature, 0.0, 1e9, true)?;
        check_range(p, "temperature_discount", self.temperature_discount, 0.0, 1.0, true)?;
        check_range(p, "min_temperature", self.min_temperature, 0.0, self.initial_temperature, true)?;
        check_range(p, "head_pat_reward", self.head_pat_reward, -1e6, 1e6, false)?;
        check_range(p, "action_duration", self.action_duration, 0.0, 3600.0, true)?;
        check_range(p, "reward_window", self.reward_window, 0.0, 3600.0, false)?;
        check_range(p, "person_timeout", self.person_timeout, 0.0, 3600.0, true)?;
        for (i, id) in self.persons.iter().enumerate() {
            validate_person_id(id)
                .map_err(|e| ConfigError::new(format!("{}[{i}]", join(p, "persons")), e.to_string()))?;
        }
        Ok(())
    }
}

impl EngagementConfig {
    pub fn hyperparameters(&self) -> Vec<(String, f64)> {
        [
            ("learning_rate", self.learning_rate),
            ("discount", self.discount),
            ("initial_temperature", self.initial_temperature),
            ("temperature_discount", self.temperature_discount),
            ("min_temperature", self.min_temperature),
            ("head_pat_reward", self.head_pat_reward),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_string(), v))
        .collect()
    }
}

/// The whole of `config/engagement.yaml`: the section under its top-level key `engagement`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EngagementFile {
    pub engagement: EngagementConfig,
}

impl Validate for EngagementFile {
    fn validate(&self, p: &str) -> Result<(), ConfigError> {
        self.engagement.validate(&join(p, "engagement"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unknown_person_is_a_plain_string() {
        for (u, s) in
            [(UnknownPerson::Guest, "guest"), (UnknownPerson::Ignore, "ignore"), (UnknownPerson::Register, "register")]
        {
            assert_eq!(serde_yaml::to_string(&u).unwrap().trim(), s);
            assert_eq!(serde_yaml::from_str::<UnknownPerson>(s).unwrap(), u);
        }
        let e = serde_yaml::from_str::<UnknownPerson>("Guest").unwrap_err().to_string();
        assert!(e.contains("not one of guest, ignore, register"), "{e}");
    }

    #[test]
    fn person_timeout_is_checked() {
        let c = EngagementConfig { person_timeout: 0.0, ..Default::default() };
        assert_eq!(c.validate("engagement").unwrap_err().key, "engagement.person_timeout");
        let c = EngagementConfig { person_timeout: f64::NAN, ..Default::default() };
        assert!(c.validate("").is_err());
        let c = EngagementConfig { persons: vec!["ok".into(), "no way".into()], ..Default::default() };
        assert_eq!(c.validate("").unwrap_err().key, "persons[1]");
    }
}
