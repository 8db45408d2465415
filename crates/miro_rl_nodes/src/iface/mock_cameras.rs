//! The mock_cameras node's interface: its parameter struct ([`Params`], the whole `~` namespace)
//! and the topics it uses ([`doc`]).

use miro_e::view::PersonView;
use miro_rl_core::config::{check_range, join, ConfigError, Validate};
use miro_vision::camera::BALL_DIAMETER_M;
use serde::{Deserialize, Serialize};

use super::{topics, Dir, NodeDoc, TopicDoc};

/// The mock_cameras node's params (`~...`); `config/mock_cameras.yaml` holds these defaults.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    /// px: the frames' size (MiRo-E's default is 640x360), 16x16 .. 1920x1080.
    pub width: u32,
    pub height: u32,
    /// Hz: frames a second per camera.
    pub rate: f64,
    /// 1 .. 100.
    pub jpeg_quality: u8,
    /// Where the person in view stands (or walks).
    pub person_view: PersonView,
    /// The ball's size (where it is comes from mock_miro's world, on `mock/ball`).
    pub ball: BallSize,
    /// The background's texture.
    pub seed: u64,
    /// The persona files whose face photos are shown when `mock/present` names them.
    pub personas: Vec<String>,
    /// The folder the personas' photos are named in (empty: `$MIRO_RL_TEST_IMAGES`).
    pub face_dir: String,
}

/// `~ball`.
#[derive(Serialize, Deserialize, Debug, Clone, Copy, PartialEq)]
#[serde(default, deny_unknown_fields)]
pub struct BallSize {
    /// m.
    pub diameter: f64,
}

impl Default for BallSize {
    fn default() -> Self {
        BallSize { diameter: BALL_DIAMETER_M }
    }
}

impl Default for Params {
    fn default() -> Self {
        Params {
            width: 640,
            height: 360,
            rate: 15.0,
            jpeg_quality: 80,
            person_view: PersonView::default(),
            ball: BallSize::default(),
            seed: 0,
            personas: Vec::new(),
            face_dir: String::new(),
        }
    }
}

impl Validate for Params {
    fn validate(&self, p: &str) -> Result<(), ConfigError> {
        check_range(p, "width", self.width as f64, 16.0, 1920.0, false)?;
        check_range(p, "height", self.height as f64, 16.0, 1080.0, false)?;
        check_range(p, "rate", self.rate, 0.0, 1000.0, true)?;
        check_range(p, "jpeg_quality", self.jpeg_quality as f64, 1.0, 100.0, false)?;
        self.person_view.validate().map_err(|problem| ConfigError::new(join(p, "person_view"), problem))?;
        check_range(&join(p, "ball"), "diameter", self.ball.diameter, 0.0, 10.0, true)
    }
}

/// The node's interface, as the docs show it.
pub fn doc() -> NodeDoc {
    NodeDoc::new::<Params>(
        "mock_cameras",
        vec![
            TopicDoc::topic(Dir::Subscribes, &topics::ODOM_RELATIVE),
            TopicDoc::topic(Dir::Subscribes, &topics::JOINTS_RELATIVE),
            TopicDoc::topic(Dir::Subscribes, &topics::MOCK_PRESENT),
            TopicDoc::topic(Dir::Subscribes, &topics::MOCK_BALL),
            TopicDoc::topic(Dir::Publishes, &topics::CAML),
            TopicDoc::topic(Dir::Publishes, &topics::CAMR),
        ],
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_config_file_holds_the_defaults() {
        let text = include_str!("../../../../config/mock_cameras.yaml");
        let p: Params = miro_rl_core::config::from_yaml(text, "").unwrap();
        assert_eq!(p, Params::default());
        p.validate("").unwrap();
    }

    #[test]
    fn params_name_the_refused_key() {
        for (yaml, key) in [
            ("width: 8\n", "width"),
            ("height: 5000\n", "height"),
            ("rate: 0.0\n", "rate"),
            ("jpeg_quality: 0\n", "jpeg_quality"),
            ("person_view:\n  distance: -1.0\n", "person_view"),
            ("person_view:\n  walk: {start: 1.0, speed: 0.0, distance: 0.4}\n", "person_view"),
            ("ball:\n  diameter: .nan\n", "ball.diameter"),
        ] {
            let e = miro_rl_core::config::from_yaml::<Params>(yaml, "").unwrap_err();
            assert_eq!(e.key, key, "{yaml}");
        }
        assert!(miro_rl_core::config::from_yaml::<Params>("seed: -1\n", "").is_err());
        assert!(miro_rl_core::config::from_yaml::<Params>("ball:\n  x: 1.0\n", "").is_err());
        let walk: Params =
            miro_rl_core::config::from_yaml("person_view:\n  walk: {start: 6.0, speed: -0.04, distance: 0.4}\n", "")
                .unwrap();
        assert!(walk.person_view.walk.is_some());
    }

    #[test]
    fn the_doc_lists_every_topic() {
        let d = doc();
        let names: Vec<&str> = d.topics.iter().map(|t| t.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "sensors/odom",
                "sensors/kinematic_joints",
                "mock/present",
                "mock/ball",
                "sensors/caml/compressed",
                "sensors/camr/compressed"
            ]
        );
        assert!(d.params.iter().any(|(k, v)| k == "ball/diameter" && v == "0.055"), "{:?}", d.params);
    }
}
