//! The miro_bridge node's interface: its parameter struct and the topics it uses.
//!
//! The params are the node's whole private namespace (`~`), read in one go by
//! [`crate::common::node_params`]: `config/bridge.yaml` and `config/dock.yaml` are loaded there by
//! the launch files, and every value they set is the default written here (a test checks).

use miro_e::arbiter::ArbiterConfig;
use miro_e::behaviour::DockConfig;
use miro_e::controller::{AvoidConfig, BallConfig, ControllerConfig, FaceConfig, HeadConfig, SoundConfig};
use miro_e::safety::SafetyConfig;
use miro_e::touch::TouchConfig;
use miro_rl_core::config::{check_range, join, ConfigError, Validate};
use serde::{Deserialize, Serialize};

use super::topics::*;
use super::{Dir, NodeDoc, TopicDoc};

/// The node's name, as the launch files run it.
pub const NODE: &str = "miro_bridge";

/// The fastest control rate, Hz (MiRo-E's own loop runs at 50 Hz).
pub const MAX_CONTROL_RATE: f64 = 100.0;

/// The closed-loop behaviours and the safety rules: `miro_e::controller::ControllerConfig` but
/// its `dock`, which is the node's `~dock` (shared with the mock in config/dock.yaml).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct ControllerParams {
    pub safety: SafetyConfig,
    pub head: HeadConfig,
    pub ball: BallConfig,
    pub sound: SoundConfig,
    pub face: FaceConfig,
    pub avoid: AvoidConfig,
}

/// miro_bridge's params.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    /// The robot's name, for MiRo-E's topics `/<robot>/...` (empty: `$MIRO_ROBOT_NAME`, else
    /// `miro`; read through `common::robot_name`).
    pub robot: String,
    /// Control frames to `/<robot>/control/*` per second (as the MDK's RobotInterface sends
    /// them), in (0, 100]. Default 50.
    pub control_rate: f64,
    /// `motion_state` reports per second (and on every change), in (0, control_rate]. Default 10.
    pub motion_rate: f64,
    /// `behaviour/status` reports per second (and on every activity, outcome and safety
    /// change), in (0, control_rate]. Default 1.
    pub status_rate: f64,
    /// An engagement action runs at most this long without a new one, seconds. Default 8.
    pub action_timeout: f64,
    /// Seconds between polls of the ROS master (the wheels stop after
    /// `controller/safety/master_timeout` without an answer), in [0, 10]; 0: no watch.
    /// Default 0.5.
    pub master_period: f64,
    pub touch: TouchConfig,
    pub controller: ControllerParams,
    pub dock: DockConfig,
}

impl Default for Params {
    fn default() -> Self {
        Params {
            robot: String::new(),
            control_rate: 50.0,
            motion_rate: 10.0,
            status_rate: 1.0,
            action_timeout: ArbiterConfig::default().action_timeout,
            master_period: 0.5,
            touch: TouchConfig::default(),
            controller: ControllerParams::default(),
            dock: DockConfig::default(),
        }
    }
}

impl Params {
    /// The controller's whole configuration: `controller` with `dock`.
    pub fn controller_config(&self) -> ControllerConfig {
        let c = self.controller.clone();
        ControllerConfig {
            safety: c.safety,
            head: c.head,
            ball: c.ball,
            sound: c.sound,
            face: c.face,
            dock: self.dock,
            avoid: c.avoid,
        }
    }

    pub fn arbiter_config(&self) -> ArbiterConfig {
        ArbiterConfig { action_timeout: self.action_timeout }
    }

    /// Control ticks between two reports at `hz` (validated: `hz` is within the control rate).
    pub fn every(&self, hz: f64) -> u64 {
        (self.control_rate / hz).round().max(1.0) as u64
    }
}

impl Validate for Params {
    fn validate(&self, p: &str) -> Result<(), ConfigError> {
        check_range(p, "control_rate", self.control_rate, 0.0, MAX_CONTROL_RATE, true)?;
        check_range(p, "motion_rate", self.motion_rate, 0.0, self.control_rate, true)?;
        check_range(p, "status_rate", self.status_rate, 0.0, self.control_rate, true)?;
        self.arbiter_config().validate(p)?;
        check_range(p, "master_period", self.master_period, 0.0, 10.0, false)?;
        self.touch.validate(&join(p, "touch"))?;
        // The dock under its own key first: the controller's check would name it controller.dock.
        self.dock.validate(&join(p, "dock"))?;
        self.controller_config().validate(&join(p, "controller"))
    }
}

/// The node's interface, for the docs.
pub fn doc() -> NodeDoc {
    use Dir::{Publishes, Subscribes};
    NodeDoc::new::<Params>(
        NODE,
        vec![
            TopicDoc::topic(Subscribes, &SENSOR_BATTERY),
            TopicDoc::topic(Subscribes, &SENSOR_TOUCH_HEAD),
            TopicDoc::topic(Subscribes, &SENSOR_TOUCH_BODY),
            TopicDoc::topic(Subscribes, &SENSOR_ODOM),
            TopicDoc::topic(Subscribes, &SENSOR_JOINTS),
            TopicDoc::topic(Subscribes, &SENSOR_CLIFF),
            TopicDoc::topic(Subscribes, &SENSOR_SONAR),
            TopicDoc::topic(Subscribes, &BALL),
            TopicDoc::topic(Subscribes, &FACES),
            TopicDoc::topic(Subscribes, &SOUND),
            TopicDoc::topic(Subscribes, &ENERGY_DECISION),
            TopicDoc::topic(Subscribes, &ENGAGEMENT_ACTION),
            TopicDoc::topic(Publishes, &BATTERY_VOLTAGE),
            TopicDoc::topic(Publishes, &TOUCH),
            TopicDoc::topic(Publishes, &MOTION_STATE),
            TopicDoc::topic(Publishes, &BEHAVIOUR_STATUS),
            TopicDoc::topic(Publishes, &CONTROL_CMD_VEL),
            TopicDoc::topic(Publishes, &CONTROL_JOINTS),
            TopicDoc::topic(Publishes, &CONTROL_COSMETIC),
            TopicDoc::topic(Publishes, &CONTROL_ILLUM),
        ],
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::common::parse_params;
    use crate::iface::flatten;

    const BRIDGE_YAML: &str = include_str!("../../../../config/bridge.yaml");
    const DOCK_YAML: &str = include_str!("../../../../config/dock.yaml");

    /// The node's namespace as the launch files load it: bridge.yaml, then dock.yaml.
    fn loaded() -> serde_yaml::Value {
        let mut ns: serde_yaml::Mapping = serde_yaml::from_str(BRIDGE_YAML).unwrap();
        let dock: serde_yaml::Mapping = serde_yaml::from_str(DOCK_YAML).unwrap();
        ns.extend(dock);
        serde_yaml::Value::Mapping(ns)
    }

    fn same(a: &str, b: &str) -> bool {
        match (a.parse::<f64>(), b.parse::<f64>()) {
            (Ok(x), Ok(y)) => x == y,
            _ => a == b,
        }
    }

    #[test]
    fn every_value_in_the_yamls_is_the_default() {
        let params: Params = parse_params(Some(loaded()), "/miro/miro_bridge", None).unwrap();
        assert_eq!(params, Params::default(), "the yamls set the defaults");
        let mut set = Vec::new();
        flatten("", &loaded(), &mut set);
        let defaults = doc().params;
        for (key, value) in &set {
            let d = defaults.iter().find(|(k, _)| k == key).unwrap_or_else(|| panic!("{key} is not a param"));
            assert!(same(value, &d.1), "{key}: the yaml says {value}, the default is {}", d.1);
        }
        assert!(set.len() > 30, "{set:?}");
    }

    #[test]
    fn defaults_are_valid_and_bad_values_name_their_key() {
        assert!(Params::default().validate("").is_ok());
        let cases: [(&str, Params); 8] = [
            ("control_rate", Params { control_rate: 500.0, ..Default::default() }),
            ("control_rate", Params { control_rate: 0.0, ..Default::default() }),
            ("motion_rate", Params { motion_rate: 60.0, ..Default::default() }),
            ("status_rate", Params { status_rate: f64::NAN, ..Default::default() }),
            ("action_timeout", Params { action_timeout: -1.0, ..Default::default() }),
            ("master_period", Params { master_period: 30.0, ..Default::default() }),
            ("dock.radius", Params { dock: DockConfig { radius: 0.0, ..Default::default() }, ..Default::default() }),
            (
                "touch.debounce",
                Params { touch: TouchConfig { debounce: 9.0, ..Default::default() }, ..Default::default() },
            ),
        ];
        for (key, p) in cases {
            assert_eq!(p.validate("").unwrap_err().key, key);
        }
        let mut p = Params::default();
        p.controller.avoid.block_range = 0.05;
        assert_eq!(p.validate("").unwrap_err().key, "controller.avoid.block_range");
    }

    #[test]
    fn errors_name_the_param_and_unknown_keys_are_refused() {
        let v: serde_yaml::Value = serde_yaml::from_str("control_rate: 1000\n").unwrap();
        let e = parse_params::<Params>(Some(v), "/miro/miro_bridge", Some("config/bridge.yaml".into())).unwrap_err();
        let text = miro_rl_core::error::Chain(&e).to_string();
        assert!(text.contains("/miro/miro_bridge/control_rate") && text.contains("config/bridge.yaml"), "{text}");
        let v: serde_yaml::Value = serde_yaml::from_str("controller:\n  dock:\n    x: 1.0\n").unwrap();
        assert!(parse_params::<Params>(Some(v), "/miro/miro_bridge", None).is_err(), "the dock is ~dock");
        let v: serde_yaml::Value =
            serde_yaml::from_str("robot: miro\ncontroller:\n  ball:\n    lost_after: 2\n").unwrap();
        let p: Params = parse_params(Some(v), "/miro/miro_bridge", None).unwrap();
        assert_eq!((p.robot.as_str(), p.controller_config().ball.lost_after), ("miro", 2.0));
    }

    #[test]
    fn reports_are_spaced_in_control_ticks() {
        let p = Params::default();
        assert_eq!((p.every(p.motion_rate), p.every(p.status_rate), p.every(p.control_rate)), (5, 50, 1));
    }

    #[test]
    fn the_doc_lists_the_topics_once() {
        let d = doc();
        let mut names: Vec<_> = d.topics.iter().map(|t| (t.name.clone(), t.dir)).collect();
        names.sort_by(|a, b| a.0.cmp(&b.0));
        names.dedup();
        assert_eq!(names.len(), d.topics.len());
        let v = d.topics.iter().find(|t| t.name == "battery_voltage").unwrap();
        assert_eq!((v.dir, v.ty.as_str()), (Dir::Publishes, "miro_rl_msgs/BatteryVoltage"));
    }
}
