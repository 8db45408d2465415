//! MiRo-E's camera model: pixels to directions (bearing, elevation) and back, and a ball's range from its
//! apparent radius.
//!
//! **Coordinates.** Pixel coordinates are `[x, y]` in the full frame, x to the right, y down, with the centre of
//! pixel (i, j) at (i, j): the image centre is `((W-1)/2, (H-1)/2)` (the convention of MiRo's MDK, whose "d"
//! coordinates map to pixels by `x = d_x * W169 + W/2 - 0.5`, see [`d_to_pixel`]). Directions are in the
//! camera's own body-like frame (REP 103: x forward along the optical axis, y left, z up): **bearing** is the
//! angle about z, positive to the left; **elevation** is the angle above the x-y plane, positive up. Both in
//! radians. (This is not the ROS optical frame `head_caml_optical`, whose z is forward and y down.)
//!
//! **Lens.** MiRo-E's spec gives a horizontal half-FOV of 60.6 deg and a vertical one of 31.8 deg on 16:9
//! frames. The default [`Lens::Pinhole`] takes the focal length from the horizontal half-FOV and the frame
//! width, `f = (W/2) / tan(60.6 deg)` (180.3 px at 640 wide), with square pixels. A pinhole with that focal length
//! sees +-44.9 deg vertically on a 16:9 frame, not 31.8 deg: no square-pixel pinhole fits both figures, which
//! points to a wide-angle lens with barrel distortion. An equisolid fisheye (`r = 2 f sin(theta/2)`), fitted to
//! the same horizontal half-FOV, predicts 33.0 deg vertically, much closer, and is offered as
//! [`Lens::Equisolid`]. Until someone calibrates a real MiRo-E, the pinhole stays the default (bearings are exact
//! at the centre and at the frame's left and right edges under both; in between they differ by up to ~12 deg
//! at 640 px). The mock renders with the same model it is detected with, so the tests are consistent under either.

use std::f64::consts::PI;

use miro_rl_core::vocab::Camera;

/// MiRo-E's vertical half field of view (spec), radians. Used only by [`Lens::Equisolid`]'s documentation
/// and tests: both lenses take their focal length from the horizontal figure.
pub const MIRO_E_HALF_FOV_V: f64 = 31.8 * PI / 180.0;
/// The diameter of MiRo's ball (MDK `pars.py`), metres.
pub const BALL_DIAMETER_M: f64 = 0.055;

/// How angles off the optical axis map to distances from the image centre.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Lens {
    /// `r = f tan(theta)`.
    #[default]
    Pinhole,
    /// `r = 2 f sin(theta / 2)` (an equal-area fisheye).
    Equisolid,
}

impl Lens {
    /// Distance from the image centre (px) of a ray `theta` off the axis, for focal length `f`.
    fn radius(self, theta: f64, f: f64) -> f64 {
        match self {
            Lens::Pinhole => f * theta.tan(),
            Lens::Equisolid => 2.0 * f * (theta / 2.0).sin(),
        }
    }

    /// The angle off the axis of a point `r` px from the image centre (None if the lens cannot produce it).
    fn theta(self, r: f64, f: f64) -> Option<f64> {
        match self {
            Lens::Pinhole => Some((r / f).atan()),
            Lens::Equisolid => {
                let s = r / (2.0 * f);
                (s <= 1.0).then(|| 2.0 * s.asin())
            }
        }
    }

    /// The largest angle off the axis this lens images (exclusive for the pinhole).
    fn max_theta(self) -> f64 {
        match self {
            Lens::Pinhole => PI / 2.0,
            Lens::Equisolid => PI,
        }
    }
}

/// One camera at one frame size.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraModel {
    pub width: u32,
    pub height: u32,
    /// Focal length in pixels.
    pub focal_px: f64,
    pub lens: Lens,
}

impl CameraModel {
    /// MiRo-E's camera at `width` x `height` (320x176, 640x360 or 1280x720), pinhole lens.
    pub fn miro_e(width: u32, height: u32) -> Self {
        Self::from_half_fov(width, height, Camera::HALF_FOV_H, Lens::Pinhole)
    }

    /// A camera whose horizontal half-FOV (radians, measured to the frame's left and right edges, i.e. to
    /// `W/2` px from the centre) is `half_fov_h`.
    pub fn from_half_fov(width: u32, height: u32, half_fov_h: f64, lens: Lens) -> Self {
        let half_w = width as f64 / 2.0;
        let focal_px = match lens {
            Lens::Pinhole => half_w / half_fov_h.tan(),
            Lens::Equisolid => half_w / (2.0 * (half_fov_h / 2.0).sin()),
        };
        CameraModel { width, height, focal_px, lens }
    }

    /// The same camera at another frame size (the focal length scales with the width).
    pub fn resized(&self, width: u32, height: u32) -> Self {
        CameraModel { width, height, focal_px: self.focal_px * width as f64 / self.width as f64, lens: self.lens }
    }

    /// The image centre in pixel coordinates.
    pub fn centre(&self) -> [f64; 2] {
        [(self.width as f64 - 1.0) / 2.0, (self.height as f64 - 1.0) / 2.0]
    }

    /// The unit ray through a pixel, `[forward, left, up]`.
    pub fn ray(&self, px: [f64; 2]) -> [f64; 3] {
        let [cx, cy] = self.centre();
        let (dx, dy) = (px[0] - cx, px[1] - cy);
        let r = dx.hypot(dy);
        if r == 0.0 {
            return [1.0, 0.0, 0.0];
        }
        // Beyond an equisolid lens's image circle, clamp to its rim.
        let theta = self.lens.theta(r, self.focal_px).unwrap_or(PI);
        let s = theta.sin();
        [theta.cos(), -s * dx / r, -s * dy / r]
    }

    /// Bearing (positive left) and elevation (positive up) of a pixel, radians.
    pub fn pixel_to_direction(&self, px: [f64; 2]) -> (f64, f64) {
        direction_of(self.ray(px))
    }

    /// The pixel a direction projects to, or None if the lens cannot image it (behind a pinhole).
    /// The pixel may lie outside the frame; see [`CameraModel::contains`].
    pub fn direction_to_pixel(&self, bearing: f64, elevation: f64) -> Option<[f64; 2]> {
        let (ce, se) = (elevation.cos(), elevation.sin());
        self.project([ce * bearing.cos(), ce * bearing.sin(), se])
    }

    /// Projects a point (or direction) `[forward, left, up]` in the camera frame to a pixel.
    pub fn project(&self, p: [f64; 3]) -> Option<[f64; 2]> {
        let norm = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
        if !norm.is_finite() || norm == 0.0 {
            return None;
        }
        let lateral = p[1].hypot(p[2]);
        let theta = lateral.atan2(p[0]);
        if theta >= self.lens.max_theta() {
            return None;
        }
        let [cx, cy] = self.centre();
        if lateral == 0.0 {
            return Some([cx, cy]);
        }
        let r = self.lens.radius(theta, self.focal_px);
        Some([cx - r * p[1] / lateral, cy - r * p[2] / lateral])
    }

    /// Whether a pixel coordinate lies inside the frame.
    pub fn contains(&self, px: [f64; 2]) -> bool {
        px[0] >= -0.5 && px[1] >= -0.5 && px[0] < self.width as f64 - 0.5 && px[1] < self.height as f64 - 0.5
    }

    /// The angular radius (radians) of a disc seen with its centre at `centre` and radius `radius_px`,
    /// measured across the disc perpendicular to the direction from the image centre (where a sphere's
    /// image is not stretched by the projection): half the angle between the rays through the two edge points.
    pub fn angular_radius(&self, centre: [f64; 2], radius_px: f64) -> f64 {
        let [cx, cy] = self.centre();
        let (dx, dy) = (centre[0] - cx, centre[1] - cy);
        let r = dx.hypot(dy);
        let (tx, ty) = if r < 1e-9 { (1.0, 0.0) } else { (-dy / r, dx / r) };
        let a = self.ray([centre[0] + tx * radius_px, centre[1] + ty * radius_px]);
        let b = self.ray([centre[0] - tx * radius_px, centre[1] - ty * radius_px]);
        let dot = (a[0] * b[0] + a[1] * b[1] + a[2] * b[2]).clamp(-1.0, 1.0);
        dot.acos() / 2.0
    }

    /// Range (m, camera to ball centre) of a ball of `diameter_m` seen at `centre` with radius `radius_px`.
    /// None for a radius that is not positive and finite.
    pub fn ball_range(&self, centre: [f64; 2], radius_px: f64, diameter_m: f64) -> Option<f64> {
        if !(radius_px > 0.0 && radius_px.is_finite() && centre[0].is_finite() && centre[1].is_finite()) {
            return None;
        }
        let alpha = self.angular_radius(centre, radius_px);
        (alpha > 0.0).then(|| diameter_m / 2.0 / alpha.sin())
    }

    /// Where a ball of `diameter_m` whose centre is at `p = [forward, left, up]` (m) appears: its centre pixel
    /// and its radius in pixels as [`CameraModel::ball_range`] measures it (the inverse of that, for the mock).
    /// None if the camera cannot image it (behind the camera, or the camera inside the ball).
    pub fn project_ball(&self, p: [f64; 3], diameter_m: f64) -> Option<([f64; 2], f64)> {
        let dist = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
        if dist.is_nan() || dist <= diameter_m / 2.0 {
            return None;
        }
        let centre = self.project(p)?;
        let alpha = (diameter_m / 2.0 / dist).asin();
        // Solve angular_radius(centre, r) = alpha for r: it grows monotonically with r; bisect.
        let (mut lo, mut hi) = (0.0, 1.0);
        while self.angular_radius(centre, hi) < alpha {
            hi *= 2.0;
            if hi > 1e7 {
                return None;
            }
        }
        for _ in 0..60 {
            let mid = (lo + hi) / 2.0;
            if self.angular_radius(centre, mid) < alpha {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        Some((centre, (lo + hi) / 2.0))
    }
}

/// Range (m) of a ball of `diameter_m` seen `radius_px` in radius at the centre of a MiRo-E frame
/// `width_px` wide (pinhole model). For a ball off the centre use [`CameraModel::ball_range`].
pub fn range_from_radius(radius_px: f64, width_px: u32, diameter_m: f64) -> Option<f64> {
    let cam = CameraModel::miro_e(width_px, width_px * 9 / 16);
    cam.ball_range(cam.centre(), radius_px, diameter_m)
}

/// Bearing and elevation of a unit (or any non-zero) vector `[forward, left, up]`.
pub fn direction_of(v: [f64; 3]) -> (f64, f64) {
    (v[1].atan2(v[0]), v[2].atan2(v[0].hypot(v[1])))
}

/// The width of a 16:9 frame of this height, as MiRo's MDK computes it for "d" coordinates.
fn w169(height: u32) -> f64 {
    (height as f64 * 16.0 / 9.0).round()
}

/// MDK "d" normalised coordinates to pixels: `x = d_x * W169 + W/2 - 0.5`, `y = d_y * W169 + H/2 - 0.5`,
/// with `W169 = round(H * 16 / 9)` (MDK `camera_model.py`).
pub fn d_to_pixel(d: [f64; 2], width: u32, height: u32) -> [f64; 2] {
    let s = w169(height);
    [d[0] * s + width as f64 / 2.0 - 0.5, d[1] * s + height as f64 / 2.0 - 0.5]
}

/// Pixels to MDK "d" normalised coordinates (the inverse of [`d_to_pixel`]).
pub fn pixel_to_d(px: [f64; 2], width: u32, height: u32) -> [f64; 2] {
    let s = w169(height);
    [(px[0] - width as f64 / 2.0 + 0.5) / s, (px[1] - height as f64 / 2.0 + 0.5) / s]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn deg(x: f64) -> f64 {
        x.to_radians()
    }

    #[test]
    fn focal_length_and_edges() {
        let cam = CameraModel::miro_e(640, 360);
        assert!((cam.focal_px - 180.3).abs() < 0.1, "{}", cam.focal_px);
        // The frame's left edge (x = -0.5) is 60.6 deg to the left, the right edge as far right.
        let (b, e) = cam.pixel_to_direction([-0.5, 179.5]);
        assert!((b - Camera::HALF_FOV_H).abs() < 1e-9 && e.abs() < 1e-9, "{b} {e}");
        let (b, _) = cam.pixel_to_direction([639.5, 179.5]);
        assert!((b + Camera::HALF_FOV_H).abs() < 1e-9);
        // Up in the image is up in the world.
        let (_, e) = cam.pixel_to_direction([319.5, 0.0]);
        assert!(e > deg(40.0) && e < deg(46.0), "{}", e.to_degrees());
        // The same camera at 320x176 has half the focal length.
        let small = cam.resized(320, 176);
        assert!((small.focal_px - cam.focal_px / 2.0).abs() < 1e-9);
        assert_eq!(small.centre(), [159.5, 87.5]);
    }

    #[test]
    fn equisolid_fits_the_vertical_fov_better() {
        let pin = CameraModel::miro_e(640, 360);
        let fish = CameraModel::from_half_fov(640, 360, Camera::HALF_FOV_H, Lens::Equisolid);
        let (b, _) = fish.pixel_to_direction([-0.5, 179.5]);
        assert!((b - Camera::HALF_FOV_H).abs() < 1e-9);
        let v_pin = pin.pixel_to_direction([319.5, -0.5]).1;
        let v_fish = fish.pixel_to_direction([319.5, -0.5]).1;
        assert!((v_fish - MIRO_E_HALF_FOV_V).abs() < deg(1.5), "{}", v_fish.to_degrees());
        assert!((v_pin - MIRO_E_HALF_FOV_V).abs() > deg(12.0), "{}", v_pin.to_degrees());
    }

    #[test]
    fn round_trips() {
        for lens in [Lens::Pinhole, Lens::Equisolid] {
            for (w, h) in [(320, 176), (640, 360), (1280, 720)] {
                let cam = CameraModel::from_half_fov(w, h, Camera::HALF_FOV_H, lens);
                for i in 0..=20 {
                    for j in 0..=20 {
                        let px = [i as f64 * (w as f64 - 1.0) / 20.0, j as f64 * (h as f64 - 1.0) / 20.0];
                        let (b, e) = cam.pixel_to_direction(px);
                        let back = cam.direction_to_pixel(b, e).unwrap();
                        assert!((back[0] - px[0]).abs() < 1e-6 && (back[1] - px[1]).abs() < 1e-6, "{lens:?} {px:?}");
                    }
                }
                for b in [-50.0, -20.0, 0.0, 10.0, 45.0] {
                    for e in [-25.0, 0.0, 5.0, 30.0] {
                        let px = cam.direction_to_pixel(deg(b), deg(e)).unwrap();
                        let (b2, e2) = cam.pixel_to_direction(px);
                        assert!((b2 - deg(b)).abs() < 1e-9 && (e2 - deg(e)).abs() < 1e-9);
                    }
                }
            }
        }
        // Left of the centre is a positive bearing; behind a pinhole is nothing.
        let cam = CameraModel::miro_e(640, 360);
        assert!(cam.pixel_to_direction([100.0, 179.5]).0 > 0.0);
        assert!(cam.direction_to_pixel(deg(100.0), 0.0).is_none());
        assert!(cam.project([-1.0, 0.0, 0.0]).is_none());
        assert!(cam.project([f64::NAN, 0.0, 0.0]).is_none());
    }

    #[test]
    fn ball_range_inverts_project_ball() {
        let cam = CameraModel::miro_e(640, 360);
        for p in [[0.3, 0.0, 0.0], [0.5, 0.2, -0.1], [1.5, -0.8, 0.3], [0.12, 0.05, 0.04], [3.0, 1.0, 0.5]] {
            let (centre, r) = cam.project_ball(p, BALL_DIAMETER_M).unwrap();
            let range = cam.ball_range(centre, r, BALL_DIAMETER_M).unwrap();
            let d = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
            assert!((range - d).abs() / d < 1e-6, "{p:?}: {range} vs {d}");
        }
        // At the centre: r = f * tan(asin(0.0275 / d)); 1 m gives about 4.96 px at 640 wide.
        let r1 = cam.project_ball([1.0, 0.0, 0.0], BALL_DIAMETER_M).unwrap().1;
        assert!((r1 - 180.3 * (0.0275f64).asin().tan()).abs() < 0.05, "{r1}");
        let range = range_from_radius(r1, 640, BALL_DIAMETER_M).unwrap();
        assert!((range - 1.0).abs() < 1e-3, "{range}");
        assert!(range_from_radius(0.0, 640, BALL_DIAMETER_M).is_none());
        assert!(range_from_radius(f64::NAN, 640, BALL_DIAMETER_M).is_none());
        assert!(cam.project_ball([0.01, 0.0, 0.0], BALL_DIAMETER_M).is_none());
    }

    #[test]
    fn d_coordinates() {
        assert_eq!(d_to_pixel([0.0, 0.0], 640, 360), [319.5, 179.5]);
        assert_eq!(d_to_pixel([0.5, 0.0], 640, 360), [639.5, 179.5]);
        // 320x176: W169 = round(176 * 16 / 9) = 313.
        let px = d_to_pixel([0.25, -0.1], 320, 176);
        assert!((px[0] - (0.25 * 313.0 + 159.5)).abs() < 1e-9);
        let d = pixel_to_d(px, 320, 176);
        assert!((d[0] - 0.25).abs() < 1e-12 && (d[1] + 0.1).abs() < 1e-12);
    }
}
