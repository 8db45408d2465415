//! The safety layer's words: its configuration, the sensor streams the wheels depend on, what
//! it reports, and what it allows at one instant.

use miro_rl_core::config::{check_range, ConfigError, Validate};
use serde::{Deserialize, Serialize};
use strum::{EnumIter, EnumString, IntoStaticStr};

/// The safety rules' parameters. `config/…yaml` key `safety`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SafetyConfig {
    /// Below this (0..1) a cliff sensor sees no floor. Default 0.4 (the MDK's 6 of 15 levels).
    pub cliff_threshold: f64,
    /// Forward speed starts falling at this sonar range, metres. Default 0.25.
    pub sonar_slow: f64,
    /// No forward motion at or inside this sonar range, metres. Default 0.10.
    pub sonar_stop: f64,
    /// A stream with no reading for this long, seconds, stops the wheels. Default 0.5.
    pub stale_after: f64,
    /// Treat a sonar reading of exactly 0 as "too close to measure" (stop) rather than
    /// "nothing in range". MiRo's GUI shows 0 as "short"; the default (false) follows the
    /// reference notes' reading of 0 as nothing.
    pub zero_means_near: bool,
    /// The wheels stop once the ROS master has not answered for this long, seconds. Default 1.5.
    pub master_timeout: f64,
}

impl Default for SafetyConfig {
    fn default() -> Self {
        SafetyConfig {
            cliff_threshold: 0.4,
            sonar_slow: 0.25,
            sonar_stop: 0.10,
            stale_after: 0.5,
            zero_means_near: false,
            master_timeout: 1.5,
        }
    }
}

impl Validate for SafetyConfig {
    fn validate(&self, p: &str) -> Result<(), ConfigError> {
        check_range(p, "cliff_threshold", self.cliff_threshold, 0.0, 1.0, true)?;
        check_range(p, "sonar_stop", self.sonar_stop, 0.0, 1.0, false)?;
        check_range(p, "sonar_slow", self.sonar_slow, self.sonar_stop, 1.0, true)?;
        check_range(p, "stale_after", self.stale_after, 0.0, 10.0, true)?;
        check_range(p, "master_timeout", self.master_timeout, 0.0, 60.0, true)
    }
}

/// The sensor streams the wheels depend on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, IntoStaticStr, EnumString, EnumIter)]
#[serde(rename_all = "snake_case")]
#[strum(serialize_all = "snake_case")]
pub enum Stream {
    Cliff,
    Sonar,
    Odometry,
}

impl Stream {
    pub const ALL: [Stream; 3] = [Stream::Cliff, Stream::Sonar, Stream::Odometry];

    pub fn label(self) -> &'static str {
        self.into()
    }
}

/// What safety reports, each once when it changes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum SafetyEvent {
    /// No reading from this stream for `stale_after` (`age` None: none ever): wheels stopped.
    Stale {
        stream: Stream,
        age: Option<f64>,
    },
    /// The stream is back.
    Recovered {
        stream: Stream,
    },
    /// A cliff sensor sees no floor: forward motion blocked.
    Cliff {
        left: f32,
        right: f32,
    },
    CliffCleared,
    /// Something at or inside `sonar_stop`: forward motion blocked.
    Obstacle {
        range: f64,
    },
    ObstacleCleared,
    /// The ROS master has not answered for `age` seconds: wheels stopped.
    MasterLost {
        age: f64,
    },
    /// The master answers again.
    MasterBack,
}

/// What safety allows at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gate {
    /// False when a stream is stale: the wheels stay still.
    pub wheels: bool,
    /// The share of a forward speed that may pass, 0..1 (backing is never scaled).
    pub forward: f64,
    pub cliff: bool,
    /// The sonar's range when it sees something.
    pub obstacle: Option<f64>,
}

impl Gate {
    /// Forward motion is stopped (cliff, obstacle at the stop range, or stale streams).
    pub fn forward_blocked(&self) -> bool {
        !self.wheels || self.forward <= 0.0
    }
}
