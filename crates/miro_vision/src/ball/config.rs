//! The ball detector's settings: [`BallConfig`] and its file form [`BallFile`].

use miro_rl_core::config::{check_finite, check_range, join, ConfigError, Validate};
use serde::{Deserialize, Serialize};

use crate::camera::BALL_DIAMETER_M;

/// Ball detector settings (YAML section `ball`, unknown keys refused).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BallConfig {
    /// Lowest `[H, S, V]` of the ball's colour (OpenCV scale: H 0..=180, S and V 0..=255).
    pub hsv_min: [u8; 3],
    /// Highest `[H, S, V]`; an H below `hsv_min`'s wraps through 0.
    pub hsv_max: [u8; 3],
    /// Smallest and largest ball radius reported, full-frame pixels.
    pub min_radius_px: f32,
    pub max_radius_px: f32,
    /// Least fraction of the fitted circle's in-frame area the blob must cover (1 = a full disc).
    pub min_fill: f32,
    /// Largest RMS distance of the blob's edge from the fitted circle, as a fraction of the radius.
    pub max_fit_error: f32,
    /// Least fraction of the fitted disc that must lie inside the frame (a ball cut by the edge).
    pub min_visible: f32,
    /// Least median colour contrast across the rim (RGB distance, 0..=441, between points 2.5 px inside and
    /// outside it): a ball has a sharp edge, a blotch of colour on a wall does not.
    pub min_edge_contrast: f32,
    /// The ball's diameter in metres, for its range.
    pub diameter_m: f64,
    /// Detection scale: frames wider than this are box-averaged down by 2, 4 or 8 before detection
    /// (results are always in full-frame pixels).
    pub max_width: u32,
}

impl Default for BallConfig {
    fn default() -> Self {
        BallConfig {
            hsv_min: [90, 80, 80],
            hsv_max: [150, 255, 255],
            min_radius_px: 4.0,
            max_radius_px: 250.0,
            min_fill: 0.8,
            max_fit_error: 0.08,
            min_visible: 0.4,
            min_edge_contrast: 40.0,
            diameter_m: BALL_DIAMETER_M,
            max_width: 640,
        }
    }
}

impl Validate for BallConfig {
    fn validate(&self, prefix: &str) -> Result<(), ConfigError> {
        for (key, v) in [("hsv_min", self.hsv_min), ("hsv_max", self.hsv_max)] {
            if v[0] > 180 {
                return Err(ConfigError::new(join(prefix, key), format!("hue {} is above 180 (OpenCV scale)", v[0])));
            }
        }
        for (i, name) in [(1, "saturation"), (2, "value")] {
            if self.hsv_min[i] > self.hsv_max[i] {
                return Err(ConfigError::new(
                    join(prefix, "hsv_min"),
                    format!("{name} {} is above hsv_max's {}", self.hsv_min[i], self.hsv_max[i]),
                ));
            }
        }
        check_range(prefix, "min_radius_px", self.min_radius_px as f64, 1.0, 10_000.0, false)?;
        check_range(prefix, "max_radius_px", self.max_radius_px as f64, 1.0, 10_000.0, false)?;
        if self.min_radius_px > self.max_radius_px {
            return Err(ConfigError::new(join(prefix, "min_radius_px"), "is above max_radius_px"));
        }
        check_range(prefix, "min_fill", self.min_fill as f64, 0.0, 1.0, true)?;
        check_range(prefix, "max_fit_error", self.max_fit_error as f64, 0.0, 1.0, true)?;
        check_range(prefix, "min_visible", self.min_visible as f64, 0.0, 1.0, true)?;
        check_range(prefix, "min_edge_contrast", self.min_edge_contrast as f64, 0.0, 442.0, false)?;
        check_finite(prefix, "diameter_m", self.diameter_m)?;
        check_range(prefix, "diameter_m", self.diameter_m, 0.0, 10.0, true)?;
        check_range(prefix, "max_width", self.max_width as f64, 16.0, 65_535.0, false)?;
        Ok(())
    }
}

/// A ball config file: the section under its top-level key `ball`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BallFile {
    pub ball: BallConfig,
}

impl Validate for BallFile {
    fn validate(&self, prefix: &str) -> Result<(), ConfigError> {
        self.ball.validate(&join(prefix, "ball"))
    }
}
