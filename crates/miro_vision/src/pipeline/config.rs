//! The pipeline's settings: [`VisionConfig`] (detector, tracks, enrollment, largest frame) and
//! [`EnrollConfig`].

use serde::{Deserialize, Serialize};

use miro_rl_core::config::{check_range, join, ConfigError, Validate};

use crate::face::DetectorConfig;
use crate::track::TrackConfig;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EnrollConfig {
    /// Seconds between two samples of the face being enrolled.
    pub sample_interval: f64,
    /// Enrollment ends early once it has this many samples.
    pub max_samples: usize,
    /// Fewer samples than this at the end: refused.
    pub min_samples: usize,
    /// Longest enrollment a request may ask for, seconds.
    pub max_duration: f64,
}

impl Default for EnrollConfig {
    fn default() -> Self {
        EnrollConfig { sample_interval: 0.3, max_samples: 8, min_samples: 3, max_duration: 60.0 }
    }
}

impl Validate for EnrollConfig {
    fn validate(&self, p: &str) -> Result<(), ConfigError> {
        check_range(p, "sample_interval", self.sample_interval, 0.0, 60.0, false)?;
        check_range(p, "max_samples", self.max_samples as f64, 1.0, 1000.0, false)?;
        check_range(p, "min_samples", self.min_samples as f64, 1.0, self.max_samples as f64, false)?;
        check_range(p, "max_duration", self.max_duration, 0.0, 3600.0, true)?;
        Ok(())
    }
}

impl EnrollConfig {
    /// The duration an enroll request (`miro_rl_msgs/Enroll`'s `duration`) asks for, as
    /// [`Input::Enroll`] takes it: 0 asks for `default`; anything else is passed on as given, and
    /// the pipeline refuses it unless it is in (0, `max_duration`] (negative, NaN, infinite, too long).
    pub fn requested_duration(requested: f32, default: f64) -> f64 {
        if requested == 0.0 {
            default
        } else {
            f64::from(requested)
        }
    }

    /// How long a caller waits for the answer to an enroll request: the longest enrollment
    /// allowed plus `margin` seconds, whatever the request asked for (a config that passed
    /// [`Validate`] and a finite, non-negative margin give a finite wait).
    pub fn reply_timeout(&self, margin: f64) -> std::time::Duration {
        std::time::Duration::try_from_secs_f64(self.max_duration + margin)
            .unwrap_or(std::time::Duration::from_secs(3600))
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VisionConfig {
    pub detector: DetectorConfig,
    pub tracks: TrackConfig,
    pub enroll: EnrollConfig,
    /// Frames larger than this are refused (pixels).
    pub max_width: u32,
    pub max_height: u32,
}

impl Default for VisionConfig {
    fn default() -> Self {
        VisionConfig {
            detector: DetectorConfig::default(),
            tracks: TrackConfig::default(),
            enroll: EnrollConfig::default(),
            max_width: 1920,
            max_height: 1080,
        }
    }
}

impl Validate for VisionConfig {
    fn validate(&self, p: &str) -> Result<(), ConfigError> {
        self.detector.validate(&join(p, "detector"))?;
        self.tracks.validate(&join(p, "tracks"))?;
        self.enroll.validate(&join(p, "enroll"))?;
        check_range(p, "max_width", self.max_width as f64, 1.0, 16384.0, false)?;
        check_range(p, "max_height", self.max_height as f64, 1.0, 16384.0, false)?;
        Ok(())
    }
}
