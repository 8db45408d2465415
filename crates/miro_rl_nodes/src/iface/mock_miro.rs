//! The mock_miro node's interface: its parameter struct and the topics it uses.

use miro_e::behaviour::{DockConfig, Pose};
use miro_hearing::MotorNoise;
use miro_mock::{BatteryModel, RoomConfig, UserSchedule};
use miro_rl_core::config::{check_finite, check_range, join, ConfigError, Validate};
use serde::{Deserialize, Serialize};

use super::{topics, Dir, NodeDoc, TopicDoc};

/// The mock's private params (`~...`: config/mock.yaml, and config/dock.yaml for `dock`, which
/// the bridge reads too: both use `miro_e::behaviour::DockConfig`), read whole by
/// `common::node_params`. The defaults are written here and in the sections' own `Default`s.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    /// The robot's name (empty: `$MIRO_ROBOT_NAME`, else `miro`; see `common::robot_name`).
    pub robot: String,
    /// Hz: the sensor topics, as MiRo-E publishes them (1..1000).
    pub rate: f64,
    /// Hz: `person` messages while someone is in view (0.1..rate).
    pub person_rate: f64,
    /// Publish `person` (false when the mock's cameras show the person and the vision node names them).
    pub publish_person: bool,
    pub seed: u64,
    pub start_pose: Pose,
    /// Persona files of the scripted users, in the order they come.
    pub personas: Vec<String>,
    pub battery: BatteryModel,
    pub users: UserSchedule,
    pub dock: DockConfig,
    /// Publish `ball` percepts from the world's geometry (as the vision node would).
    pub publish_ball: bool,
    /// Hz of those (0.1..rate).
    pub ball_rate: f64,
    /// Publish `/<robot>/sensors/mics`: 40 blocks a second of 4 x 500 samples at 20 kHz.
    pub mics: bool,
    /// The microphones hear the robot's own motors.
    pub motor_noise: MotorNoise,
    /// The world round the robot, odometry frame.
    pub world: RoomConfig,
}

impl Default for Params {
    fn default() -> Self {
        Params {
            robot: String::new(),
            rate: 50.0,
            person_rate: 5.0,
            publish_person: true,
            seed: 0,
            start_pose: Pose { x: 0.3, y: 0.0, theta: 0.0 },
            personas: vec![],
            battery: BatteryModel::default(),
            users: UserSchedule::default(),
            dock: DockConfig::default(),
            publish_ball: false,
            ball_rate: 15.0,
            mics: true,
            motor_noise: MotorNoise::default(),
            world: RoomConfig::demo(),
        }
    }
}

impl Validate for Params {
    fn validate(&self, p: &str) -> Result<(), ConfigError> {
        check_range(p, "rate", self.rate, 1.0, 1000.0, false)?;
        check_range(p, "person_rate", self.person_rate, 0.1, self.rate, false)?;
        check_range(p, "ball_rate", self.ball_rate, 0.1, self.rate, false)?;
        let pose = join(p, "start_pose");
        check_finite(&pose, "x", self.start_pose.x)?;
        check_finite(&pose, "y", self.start_pose.y)?;
        check_finite(&pose, "theta", self.start_pose.theta)?;
        self.battery.validate(&join(p, "battery"))?;
        self.users.validate(&join(p, "users"))?;
        self.dock.validate(&join(p, "dock"))?;
        self.motor_noise.validate(&join(p, "motor_noise"))?;
        self.world.validate(&join(p, "world"))
    }
}

/// The mock's interface, for the docs.
pub fn doc() -> NodeDoc {
    use Dir::{Publishes, Subscribes};
    NodeDoc::new::<Params>(
        "mock_miro",
        vec![
            TopicDoc::topic(Publishes, &topics::SENSOR_BATTERY),
            TopicDoc::topic(Publishes, &topics::SENSOR_TOUCH_HEAD),
            TopicDoc::topic(Publishes, &topics::SENSOR_TOUCH_BODY),
            TopicDoc::topic(Publishes, &topics::SENSOR_ODOM),
            TopicDoc::topic(Publishes, &topics::SENSOR_JOINTS),
            TopicDoc::topic(Publishes, &topics::SENSOR_FLAGS),
            TopicDoc::topic(Publishes, &topics::SENSOR_PACKAGE),
            TopicDoc::topic(Publishes, &topics::SENSOR_CLIFF),
            TopicDoc::topic(Publishes, &topics::SENSOR_SONAR),
            TopicDoc::topic(Publishes, &topics::SENSOR_MICS),
            TopicDoc::topic(Publishes, &topics::PERSON),
            TopicDoc::topic(Publishes, &topics::BALL),
            TopicDoc::topic(Publishes, &topics::MOCK_PRESENT),
            TopicDoc::topic(Publishes, &topics::MOCK_BALL),
            TopicDoc::topic(Publishes, &topics::MOCK_SUMMARY),
            TopicDoc::topic(Subscribes, &topics::CONTROL_CMD_VEL),
            TopicDoc::topic(Subscribes, &topics::CONTROL_JOINTS),
            TopicDoc::topic(Subscribes, &topics::CONTROL_COSMETIC),
            TopicDoc::topic(Subscribes, &topics::CONTROL_ILLUM),
            TopicDoc::topic(Subscribes, &topics::MOTION_STATE),
            TopicDoc::topic(Subscribes, &topics::MOCK_TELEPORT),
            TopicDoc::topic(Subscribes, &topics::MOCK_SET_BALL),
            TopicDoc::topic(Subscribes, &topics::MOCK_PAUSE),
        ],
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::common::parse_params;

    fn yaml(text: &str) -> serde_yaml::Value {
        serde_yaml::from_str(text).unwrap()
    }

    fn parse(value: serde_yaml::Value) -> Result<Params, crate::common::NodeError> {
        parse_params(Some(value), "/miro/mock_miro", Some("mock.yaml".into()))
    }

    #[test]
    fn the_config_files_hold_the_defaults() {
        // As the launch files load them: mock.yaml and dock.yaml into the node's namespace.
        let mut v = yaml(include_str!("../../../../config/mock.yaml"));
        let dock = yaml(include_str!("../../../../config/dock.yaml"));
        let (serde_yaml::Value::Mapping(m), serde_yaml::Value::Mapping(d)) = (&mut v, dock) else { panic!("mappings") };
        m.extend(d);
        assert_eq!(parse(v).expect("config/mock.yaml + dock.yaml"), Params::default());
        Params::default().validate("").unwrap();
    }

    #[test]
    fn bad_values_are_errors_naming_the_key() {
        for (text, key) in [
            ("rate: 0.5", "/miro/mock_miro/rate"),
            ("rate: 5000", "/miro/mock_miro/rate"),
            ("person_rate: 60", "/miro/mock_miro/person_rate"),
            ("ball_rate: 0", "/miro/mock_miro/ball_rate"),
            ("seed: -1", "/miro/mock_miro/seed"),
            ("start_pose: {x: .nan, y: 0, theta: 0}", "/miro/mock_miro/start_pose/x"),
            ("battery: {run_time: 0}", "/miro/mock_miro/battery/run_time"),
            ("dock: {radius: -1}", "/miro/mock_miro/dock/radius"),
            ("motor_noise: {corner_hz: 1}", "/miro/mock_miro/motor_noise/corner_hz"),
            ("world: {noise_rms: .nan}", "/miro/mock_miro/world/noise_rms"),
            ("rates: 5", "/miro/mock_miro/rates"),
        ] {
            let e = parse(yaml(text)).unwrap_err().to_string();
            assert!(e.contains(key) && e.contains("mock.yaml"), "{text}: {e}");
        }
    }

    #[test]
    fn the_doc_lists_the_topics_and_params() {
        let d = doc();
        assert!(d.topics.iter().any(|t| t.name == "/<robot>/sensors/battery" && t.dir == Dir::Publishes));
        assert!(d.topics.iter().any(|t| t.name == "mock/summary" && t.latched));
        assert!(d.params.iter().any(|(k, v)| k == "battery/time_scale" && v == "1.0"), "{:?}", d.params);
    }
}
