//! The hearing node's interface: its parameter struct and the topics it uses.

use miro_hearing::{HearingConfig, MotorThresholds, BLOCK_SECONDS};
use miro_rl_core::config::{check_range, join, ConfigError, Validate};
use serde::{Deserialize, Serialize};

use super::{topics, Dir, NodeDoc, TopicDoc};

/// The hearing node's private params (`~...`, config/hearing.yaml), read whole by
/// `common::node_params`. The defaults are written here (and in the sections' own `Default`s).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    /// Hz: `audio_level` messages, each the mean over the blocks since the last (at most one
    /// per block: 40 Hz).
    pub level_rate: f64,
    /// s: how far a mics block's arrival may stray from 25 ms after the previous one before the
    /// stream counts as broken (`miro_hearing::BlockClock`).
    pub max_jitter: f64,
    /// Above these the robot's own motors count as running (motor noise).
    pub motors: MotorThresholds,
    /// The hearing itself (`miro_hearing::HearingConfig`).
    pub hearing: HearingConfig,
}

impl Default for Params {
    fn default() -> Self {
        Params {
            level_rate: 10.0,
            max_jitter: 0.1,
            motors: MotorThresholds::default(),
            hearing: HearingConfig::default(),
        }
    }
}

impl Validate for Params {
    fn validate(&self, prefix: &str) -> Result<(), ConfigError> {
        check_range(prefix, "level_rate", self.level_rate, 0.0, 1.0 / BLOCK_SECONDS, true)?;
        check_range(prefix, "max_jitter", self.max_jitter, 0.0, 10.0, true)?;
        self.motors.validate(&join(prefix, "motors"))?;
        self.hearing.validate(&join(prefix, "hearing"))
    }
}

/// The hearing node's interface, for the docs.
pub fn doc() -> NodeDoc {
    NodeDoc::new::<Params>(
        "hearing",
        vec![
            TopicDoc::topic(Dir::Subscribes, &topics::MICS),
            TopicDoc::topic(Dir::Subscribes, &topics::JOINTS_RELATIVE),
            TopicDoc::topic(Dir::Subscribes, &topics::ODOM_RELATIVE),
            TopicDoc::topic(Dir::Publishes, &topics::SOUND),
            TopicDoc::topic(Dir::Publishes, &topics::AUDIO_LEVEL),
        ],
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::common::parse_params;

    fn parse(text: &str) -> Result<Params, crate::common::NodeError> {
        parse_params(Some(serde_yaml::from_str(text).unwrap()), "/miro/hearing", Some("hearing.yaml".into()))
    }

    #[test]
    fn the_config_file_holds_the_defaults() {
        let p = parse(include_str!("../../../../config/hearing.yaml")).expect("config/hearing.yaml");
        assert_eq!(p, Params::default());
        Params::default().validate("").unwrap();
    }

    #[test]
    fn bad_values_are_errors_naming_the_key() {
        for (text, key) in [
            ("level_rate: 0", "/miro/hearing/level_rate"),
            ("level_rate: 100", "/miro/hearing/level_rate"),
            ("max_jitter: -1", "/miro/hearing/max_jitter"),
            ("motors: {joint_speed: .nan}", "/miro/hearing/motors/joint_speed"),
            ("hearing: {while_moving: sometimes}", "/miro/hearing/hearing/while_moving"),
            ("while_moving: flag", "/miro/hearing/while_moving"),
        ] {
            let e = parse(text).unwrap_err().to_string();
            assert!(e.contains(key) && e.contains("hearing.yaml"), "{text}: {e}");
        }
        let p = parse("hearing: {while_moving: flag, refine: parabolic}").unwrap();
        assert_eq!(p.hearing.while_moving, miro_hearing::WhileMoving::Flag);
    }

    #[test]
    fn the_doc_lists_the_topics_and_params() {
        let d = doc();
        assert_eq!(d.topics.len(), 5);
        assert!(d.params.iter().any(|(k, v)| k == "motors/joint_speed" && v == "0.1"), "{:?}", d.params);
    }
}
