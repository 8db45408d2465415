//! The ball detector: a saturated ball (blue by default, as MiRo's demo) found by an HSV threshold,
//! a morphological open and close, hole filling, connected components and a circle fit, keeping the largest
//! blob that is round.
//!
//! MiRo's demo (`node_detect_ball.py`) thresholds HSV, blurs, erodes and dilates twice, and runs a Hough circle
//! transform (radius 5-60 px) keeping the largest circle. Here instead every blob is fitted with a circle
//! (least squares on its sub-pixel edge points: an algebraic fit refined by Gauss-Newton on the geometric
//! distance) and kept only if its edge points lie on that circle (RMS radial error at most `max_fit_error` of the
//! radius) and it fills that circle's part inside the frame (`min_fill`): an elongated or ragged blob (a blue
//! shirt's edge, a poster) fails one or both. A ball cut by the frame's edge is fitted on its visible rim only
//! (edge points on the frame's border are not used), and reported while at least `min_visible` of its fitted
//! disc lies inside the frame.
//!
//! **HSV scale**: OpenCV's 8-bit scale, as MiRo's demo: H is hue in degrees / 2 (0..=180; blue is 120), S and V
//! are 0..=255. A range with `hsv_min[0] > hsv_max[0]` wraps through H = 0 (for red: `[170, ..]..[10, ..]`).
//!
//! Files: `config.rs` (the settings), `mask.rs` (threshold, then imageproc's morphology, hole filling and
//! components), `fit.rs` (the circle fit), `rim.rs` (the rim refined on the image), this one (the detector).

use image::RgbImage;
use serde::{Deserialize, Serialize};

use crate::camera::CameraModel;
use crate::frame::{box_downscale, scale_for, to_full_frame};

mod config;
mod fit;
mod mask;
mod rim;

pub use config::{BallConfig, BallFile};
pub use mask::rgb_to_hsv;

use fit::{disc_area_in_frame, fit_circle};
use mask::Blob;
use rim::refine_rim;

/// A ball found in one frame, in full-frame pixels.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BallSighting {
    /// Centre `[x, y]` (pixel centres at integers; may lie outside the frame for a clipped ball).
    pub centre: [f32; 2],
    pub radius: f32,
    /// Roundness in 0..=1: fill and fit quality combined (1 = a perfect full disc).
    pub score: f32,
    /// Fraction of the fitted disc inside the frame (1 = not clipped).
    pub visible: f32,
}

/// A sighting placed in the camera frame: bearing (positive left) and elevation (positive up) of its centre
/// in radians, and the range in metres from the ball's known diameter.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BallPercept {
    pub sighting: BallSighting,
    pub bearing: f64,
    pub elevation: f64,
    pub range: f64,
}

impl BallPercept {
    /// Combines a sighting with the camera that saw it (at the frame size the sighting is in).
    pub fn new(sighting: BallSighting, camera: &CameraModel, diameter_m: f64) -> Option<Self> {
        let centre = [sighting.centre[0] as f64, sighting.centre[1] as f64];
        let (bearing, elevation) = camera.pixel_to_direction(centre);
        let range = camera.ball_range(centre, sighting.radius as f64, diameter_m)?;
        Some(BallPercept { sighting, bearing, elevation, range })
    }
}

/// The detector. Holds only its config.
#[derive(Debug, Clone)]
pub struct BallDetector {
    config: BallConfig,
}

impl BallDetector {
    /// A detector with a config that must already be valid (see [`BallConfig::validate`]).
    ///
    /// [`BallConfig::validate`]: miro_rl_core::config::Validate::validate
    pub fn new(config: BallConfig) -> Self {
        BallDetector { config }
    }

    pub fn config(&self) -> &BallConfig {
        &self.config
    }

    /// Finds the ball in a full frame (reduced first if wider than `max_width`).
    pub fn detect(&mut self, img: &RgbImage) -> Option<BallSighting> {
        let scale = scale_for(img.width(), self.config.max_width);
        if scale == 1 {
            self.detect_scaled(img, 1)
        } else {
            let small = box_downscale(img, scale);
            self.detect_scaled(&small, scale)
        }
    }

    /// Finds the ball in a frame already reduced by `scale` (as [`crate::frame::decode_jpeg_scaled`] returns);
    /// the sighting is in full-frame pixels.
    pub fn detect_scaled(&mut self, img: &RgbImage, scale: u32) -> Option<BallSighting> {
        let (w, h) = (img.width() as usize, img.height() as usize);
        if w < 3 || h < 3 {
            return None;
        }
        let scale = scale.max(1) as f32;
        let c = &self.config;
        let mut m = mask::threshold(img, c.hsv_min, c.hsv_max);
        mask::clean(&mut m);
        let min_r = c.min_radius_px / scale;
        let min_area = (std::f32::consts::PI * min_r * min_r * c.min_fill * c.min_visible * 0.5).max(4.0) as u32;
        let mut best: Option<BallSighting> = None;
        for blob in &mask::blobs(&m, min_area) {
            let Some(found) = self.judge(img, blob, scale) else { continue };
            if best.is_none_or(|b| found.radius > b.radius) {
                best = Some(found);
            }
        }
        best
    }

    /// Fits a circle to a blob, checks it is a ball, and refines its rim to sub-pixel accuracy on the image.
    fn judge(&self, img: &RgbImage, blob: &Blob, scale: f32) -> Option<BallSighting> {
        let c = &self.config;
        let (w, h) = (img.width() as usize, img.height() as usize);
        if blob.edge.len() < 8 {
            return None;
        }
        let (cx, cy, r, rms) = fit_circle(&blob.edge)?;
        if rms / r > c.max_fit_error as f64 {
            return None;
        }
        let inside = disc_area_in_frame(cx, cy, r, w, h);
        let fill = blob.area as f64 / inside;
        if inside <= 0.0 || fill < c.min_fill as f64 || fill > 2.0 - c.min_fill as f64 {
            return None;
        }
        // The mask's rim is where the colour crosses a fixed threshold, biased by the rim's blend with the
        // background and JPEG's chroma blur. Refine it where the colour is half-way between the ball's and the
        // background's along rays across the rim, and insist the rim be a sharp edge (a blotch on a wall is not).
        let rim = refine_rim(img, [cx, cy], r, c)?;
        if rim.contrast < c.min_edge_contrast as f64 {
            return None;
        }
        let (cx, cy, r, rms) = match fit_circle(&rim.points) {
            Some((x, y, rr, e)) if (rr - r).abs() < 0.25 * r && (x - cx).hypot(y - cy) < 0.25 * r => (x, y, rr, e),
            _ => (cx, cy, r, rms),
        };
        let r_full = r as f32 * scale;
        if !(r_full >= c.min_radius_px && r_full <= c.max_radius_px) {
            return None;
        }
        let visible = (disc_area_in_frame(cx, cy, r, w, h) / (std::f64::consts::PI * r * r)).min(1.0);
        if visible < c.min_visible as f64 {
            return None;
        }
        let score = (fill.min(1.0 / fill) * (1.0 - rms / r)).clamp(0.0, 1.0) as f32;
        Some(BallSighting {
            centre: [to_full_frame(cx as f32, scale as u32), to_full_frame(cy as f32, scale as u32)],
            radius: r_full,
            score,
            visible: visible as f32,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::BALL_DIAMETER_M;
    use image::Rgb;
    use miro_rl_core::config::Validate;

    fn disc(w: u32, h: u32, cx: f32, cy: f32, r: f32, colour: [u8; 3]) -> RgbImage {
        RgbImage::from_fn(w, h, |x, y| {
            if (x as f32 - cx).hypot(y as f32 - cy) <= r {
                Rgb(colour)
            } else {
                Rgb([200, 190, 170])
            }
        })
    }

    #[test]
    fn hsv_matches_opencv_scale() {
        assert_eq!(rgb_to_hsv(0, 0, 255), [120, 255, 255]);
        assert_eq!(rgb_to_hsv(255, 0, 0), [0, 255, 255]);
        assert_eq!(rgb_to_hsv(0, 255, 0), [60, 255, 255]);
        assert_eq!(rgb_to_hsv(0, 255, 255), [90, 255, 255]);
        assert_eq!(rgb_to_hsv(255, 0, 255), [150, 255, 255]);
        assert_eq!(rgb_to_hsv(128, 128, 128), [0, 0, 128]);
        assert_eq!(rgb_to_hsv(0, 0, 0), [0, 0, 0]);
        // A dull blue: hue 222 deg, so H 111, S 170, V 150 for RGB (50, 80, 150).
        assert_eq!(rgb_to_hsv(50, 80, 150), [111, 170, 150]);
    }

    #[test]
    fn finds_a_flat_disc_and_not_a_bar() {
        let mut det = BallDetector::new(BallConfig::default());
        let s = det.detect(&disc(320, 176, 100.0, 80.0, 20.0, [20, 40, 220])).unwrap();
        assert!((s.centre[0] - 100.0).abs() < 0.5 && (s.centre[1] - 80.0).abs() < 0.5, "{s:?}");
        assert!((s.radius - 20.0).abs() < 1.0, "{s:?}");
        // Wrong colour: nothing.
        assert!(det.detect(&disc(320, 176, 100.0, 80.0, 20.0, [220, 40, 20])).is_none());
        // A blue bar (2:1 and 4:1 rectangles): nothing.
        for (bw, bh) in [(40, 20), (80, 20), (20, 60)] {
            let bar = RgbImage::from_fn(320, 176, |x, y| {
                if (100..100 + bw).contains(&x) && (60..60 + bh).contains(&y) {
                    Rgb([20, 40, 220])
                } else {
                    Rgb([200, 190, 170])
                }
            });
            assert!(det.detect(&bar).is_none(), "{bw}x{bh}");
        }
        // An ellipse 1.5:1: nothing.
        let ell = RgbImage::from_fn(320, 176, |x, y| {
            let (dx, dy) = ((x as f32 - 150.0) / 30.0, (y as f32 - 80.0) / 20.0);
            Rgb(if dx * dx + dy * dy <= 1.0 { [20, 40, 220] } else { [200, 190, 170] })
        });
        assert!(det.detect(&ell).is_none());
    }

    #[test]
    fn red_wraps_through_zero() {
        let cfg = BallConfig { hsv_min: [170, 100, 80], hsv_max: [10, 255, 255], ..BallConfig::default() };
        cfg.validate("ball").unwrap();
        let mut det = BallDetector::new(cfg);
        assert!(det.detect(&disc(320, 176, 200.0, 90.0, 15.0, [220, 30, 40])).is_some());
        assert!(det.detect(&disc(320, 176, 200.0, 90.0, 15.0, [30, 40, 220])).is_none());
    }

    #[test]
    fn config_validation_and_yaml() {
        let ok = BallConfig::default();
        ok.validate("ball").unwrap();
        let bad = BallConfig { hsv_min: [200, 80, 80], ..ok.clone() };
        assert_eq!(bad.validate("ball").unwrap_err().key, "ball.hsv_min");
        let bad = BallConfig { min_radius_px: 50.0, max_radius_px: 10.0, ..ok.clone() };
        assert!(bad.validate("ball").is_err());
        let bad = BallConfig { diameter_m: f64::NAN, ..ok.clone() };
        assert!(bad.validate("ball").is_err());
        let bad = BallConfig { min_fill: 0.0, ..ok.clone() };
        assert!(bad.validate("ball").is_err());
        let parsed: BallConfig =
            miro_rl_core::config::from_yaml("hsv_min: [100, 90, 60]\nmax_fit_error: 0.1\n", "ball").unwrap();
        assert_eq!(parsed.hsv_min, [100, 90, 60]);
        assert_eq!(parsed.max_fit_error, 0.1);
        assert_eq!(parsed.hsv_max, ok.hsv_max);
        assert!(miro_rl_core::config::from_yaml::<BallConfig>("colour: blue\n", "ball").is_err());
        assert!(miro_rl_core::config::from_yaml::<BallConfig>("hsv_min: [300, 0, 0]\n", "ball").is_err());
        let file: BallFile = miro_rl_core::config::from_yaml("ball:\n  min_fill: 0.7\n", "").unwrap();
        assert_eq!(file.ball.min_fill, 0.7);
        let e = miro_rl_core::config::from_yaml::<BallFile>("ball:\n  min_fill: 2.0\n", "").unwrap_err();
        assert_eq!(e.key, "ball.min_fill");
    }

    #[test]
    fn percept_from_sighting() {
        let cam = CameraModel::miro_e(640, 360);
        let (centre, r) = cam.project_ball([0.6, 0.1, 0.05], BALL_DIAMETER_M).unwrap();
        let s =
            BallSighting { centre: [centre[0] as f32, centre[1] as f32], radius: r as f32, score: 1.0, visible: 1.0 };
        let p = BallPercept::new(s, &cam, BALL_DIAMETER_M).unwrap();
        let d = (0.6f64 * 0.6 + 0.01 + 0.0025).sqrt();
        assert!((p.range - d).abs() < 1e-3 * d);
        assert!((p.bearing - (0.1f64).atan2(0.6)).abs() < 1e-5);
        assert!(p.elevation > 0.0);
    }

    #[test]
    fn fit_circle_on_an_exact_arc() {
        let pts: Vec<[f64; 2]> = (0..50)
            .map(|i| {
                let a = i as f64 / 49.0 * std::f64::consts::PI; // a half circle
                [10.0 + 7.0 * a.cos(), -3.0 + 7.0 * a.sin()]
            })
            .collect();
        let (cx, cy, r, rms) = fit_circle(&pts).unwrap();
        assert!((cx - 10.0).abs() < 1e-6 && (cy + 3.0).abs() < 1e-6 && (r - 7.0).abs() < 1e-6 && rms < 1e-6);
        assert!(fit_circle(&[[0.0, 0.0], [1.0, 1.0], [2.0, 2.0], [3.0, 3.0]]).is_none());
    }
}
