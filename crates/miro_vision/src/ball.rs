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

use image::RgbImage;
use miro_rl_core::config::{check_finite, check_range, join, ConfigError, Validate};
use serde::{Deserialize, Serialize};

use crate::camera::{CameraModel, BALL_DIAMETER_M};
use crate::frame::{box_downscale, scale_for, to_full_frame};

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

/// The detector. Holds only its config and scratch buffers (reused from frame to frame).
#[derive(Debug, Clone)]
pub struct BallDetector {
    config: BallConfig,
    scratch: Scratch,
}

#[derive(Debug, Clone, Default)]
struct Scratch {
    mask: Vec<u8>,
    tmp: Vec<u8>,
    labels: Vec<u32>,
    stack: Vec<u32>,
}

/// One connected blob.
#[derive(Debug, Clone)]
struct Blob {
    area: u32,
    edge: Vec<[f64; 2]>,
}

impl BallDetector {
    /// A detector with a config that must already be valid (see [`BallConfig::validate`]).
    pub fn new(config: BallConfig) -> Self {
        BallDetector { config, scratch: Scratch::default() }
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
        threshold(img, c.hsv_min, c.hsv_max, &mut self.scratch.mask);
        let s = &mut self.scratch;
        // Open removes speckle and thin lines; close bridges one-pixel cracks; holes (the highlight) are filled.
        morph(&mut s.mask, &mut s.tmp, w, h, Op::Erode);
        morph(&mut s.mask, &mut s.tmp, w, h, Op::Dilate);
        morph(&mut s.mask, &mut s.tmp, w, h, Op::Dilate);
        morph(&mut s.mask, &mut s.tmp, w, h, Op::Erode);
        fill_holes(&mut s.mask, &mut s.stack, w, h);
        let min_r = c.min_radius_px / scale;
        let min_area = (std::f32::consts::PI * min_r * min_r * c.min_fill * c.min_visible * 0.5).max(4.0) as u32;
        let blobs = components(&s.mask, &mut s.labels, &mut s.stack, w, h, min_area);

        let mut best: Option<BallSighting> = None;
        for blob in &blobs {
            let Some(found) = self.judge(img, blob, scale) else { continue };
            if best.map_or(true, |b| found.radius > b.radius) {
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

/// The ball's rim found along rays: sub-pixel points and the median colour contrast across it.
struct Rim {
    points: Vec<[f64; 2]>,
    contrast: f64,
}

/// Bilinear RGB sample at continuous pixel coordinates (inside the image).
fn sample(img: &RgbImage, x: f64, y: f64) -> [f64; 3] {
    let (w, h) = img.dimensions();
    let (x0, y0) = (x.floor().max(0.0) as u32, y.floor().max(0.0) as u32);
    let (x1, y1) = ((x0 + 1).min(w - 1), (y0 + 1).min(h - 1));
    let (tx, ty) = (x - x0 as f64, y - y0 as f64);
    let p = |x, y| img.get_pixel(x, y).0.map(|v| v as f64);
    let (a, b, c, d) = (p(x0, y0), p(x1, y0), p(x0, y1), p(x1, y1));
    std::array::from_fn(|k| (a[k] * (1.0 - tx) + b[k] * tx) * (1.0 - ty) + (c[k] * (1.0 - tx) + d[k] * tx) * ty)
}

fn in_range(p: [f64; 3], c: &BallConfig) -> bool {
    let [h, s, v] = rgb_to_hsv(p[0].round() as u8, p[1].round() as u8, p[2].round() as u8);
    let (lo, hi) = (c.hsv_min, c.hsv_max);
    let h_ok = if lo[0] > hi[0] { h >= lo[0] || h <= hi[0] } else { h >= lo[0] && h <= hi[0] };
    h_ok && s >= lo[1] && s <= hi[1] && v >= lo[2] && v <= hi[2]
}

/// Casts rays from the centre across the rim (from `r - d_in` to `r + d_out`): on each ray whose inner end has
/// the ball's colour and outer end does not, the rim is where the colour, projected on the line from the outer to
/// the inner colour, is half-way. The inner end stays close to the rim (1.5 px) because a ball's shading darkens
/// towards its limb, which would pull the half-way point inwards. Rays leaving the frame are skipped.
fn refine_rim(img: &RgbImage, centre: [f64; 2], r: f64, c: &BallConfig) -> Option<Rim> {
    let (w, h) = (img.width() as f64, img.height() as f64);
    let (d_in, d_out) = (1.5f64.min(0.35 * r), 2.5);
    let step = 0.25;
    let n_samples = ((d_in + d_out) / step).round() as usize + 1;
    let n_rays = ((2.0 * std::f64::consts::PI * r / 1.5).round() as usize).clamp(16, 128);
    let mut points = Vec::with_capacity(n_rays);
    let mut contrasts = Vec::with_capacity(n_rays);
    let mut prof = vec![[0.0; 3]; n_samples];
    for k in 0..n_rays {
        let a = k as f64 / n_rays as f64 * std::f64::consts::TAU;
        let (dx, dy) = (a.cos(), a.sin());
        let (x_out, y_out) = (centre[0] + (r + d_out) * dx, centre[1] + (r + d_out) * dy);
        let (x_in, y_in) = (centre[0] + (r - d_in) * dx, centre[1] + (r - d_in) * dy);
        let inside = |x: f64, y: f64| x >= 0.0 && y >= 0.0 && x <= w - 1.0 && y <= h - 1.0;
        if !inside(x_out, y_out) || !inside(x_in, y_in) {
            continue;
        }
        for (i, p) in prof.iter_mut().enumerate() {
            let s = r - d_in + i as f64 * step;
            *p = sample(img, centre[0] + s * dx, centre[1] + s * dy);
        }
        let (pin, pout) = (prof[0], prof[n_samples - 1]);
        let diff: [f64; 3] = std::array::from_fn(|i| pin[i] - pout[i]);
        let norm2 = diff.iter().map(|v| v * v).sum::<f64>();
        contrasts.push(norm2.sqrt());
        if norm2 < 1.0 || !in_range(pin, c) || in_range(pout, c) {
            continue;
        }
        let t = |p: &[f64; 3]| (0..3).map(|i| (p[i] - pout[i]) * diff[i]).sum::<f64>() / norm2;
        // The half-way crossing nearest the fitted radius.
        let mut best: Option<f64> = None;
        for i in 0..n_samples - 1 {
            let (t0, t1) = (t(&prof[i]), t(&prof[i + 1]));
            if t0 >= 0.5 && t1 < 0.5 {
                let s = r - d_in + (i as f64 + (t0 - 0.5) / (t0 - t1)) * step;
                if best.map_or(true, |b| (s - r).abs() < (b - r).abs()) {
                    best = Some(s);
                }
            }
        }
        if let Some(s) = best {
            points.push([centre[0] + s * dx, centre[1] + s * dy]);
        }
    }
    if contrasts.is_empty() {
        return None;
    }
    contrasts.sort_by(|a, b| a.total_cmp(b));
    let contrast = contrasts[contrasts.len() / 2];
    Some(Rim { points, contrast })
}

/// OpenCV-scale HSV of an RGB pixel: H 0..180, S and V 0..=255.
pub fn rgb_to_hsv(r: u8, g: u8, b: u8) -> [u8; 3] {
    let (r, g, b) = (r as i32, g as i32, b as i32);
    let max = r.max(g).max(b);
    let min = r.min(g).min(b);
    let diff = max - min;
    let s = if max == 0 { 0 } else { (255 * diff + max / 2) / max };
    if diff == 0 {
        return [0, s as u8, max as u8];
    }
    // Hue in degrees * 2 (so H8 = hue2 / 4 rounded): 0..720.
    let hue2 = if max == r {
        120 * (g - b) / diff
    } else if max == g {
        240 + 120 * (b - r) / diff
    } else {
        480 + 120 * (r - g) / diff
    };
    let hue2 = if hue2 < 0 { hue2 + 720 } else { hue2 };
    let h = ((hue2 + 2) / 4) % 180;
    [h as u8, s as u8, max as u8]
}

fn threshold(img: &RgbImage, lo: [u8; 3], hi: [u8; 3], mask: &mut Vec<u8>) {
    mask.clear();
    mask.reserve(img.width() as usize * img.height() as usize);
    let wraps = lo[0] > hi[0];
    for p in img.as_raw().chunks_exact(3) {
        let v = p[0].max(p[1]).max(p[2]);
        let on = if v < lo[2] || v > hi[2] {
            false
        } else {
            let [h, s, _] = rgb_to_hsv(p[0], p[1], p[2]);
            let h_ok = if wraps { h >= lo[0] || h <= hi[0] } else { h >= lo[0] && h <= hi[0] };
            h_ok && s >= lo[1] && s <= hi[1]
        };
        mask.push(on as u8);
    }
}

#[derive(Clone, Copy)]
enum Op {
    Erode,
    Dilate,
}

/// 3x3 erosion or dilation of a 0/1 mask, separable, the border replicated (so a ball cut by the frame's edge
/// keeps its edge pixels).
fn morph(mask: &mut [u8], tmp: &mut Vec<u8>, w: usize, h: usize, op: Op) {
    let f = |a: u8, b: u8, c: u8| match op {
        Op::Erode => a & b & c,
        Op::Dilate => a | b | c,
    };
    tmp.clear();
    tmp.resize(w * h, 0);
    for y in 0..h {
        let row = &mask[y * w..(y + 1) * w];
        let out = &mut tmp[y * w..(y + 1) * w];
        for x in 0..w {
            out[x] = f(row[x.saturating_sub(1)], row[x], row[(x + 1).min(w - 1)]);
        }
    }
    for y in 0..h {
        let (up, down) = (y.saturating_sub(1), (y + 1).min(h - 1));
        for x in 0..w {
            mask[y * w + x] = f(tmp[up * w + x], tmp[y * w + x], tmp[down * w + x]);
        }
    }
}

/// Sets every background pixel not 4-connected to the frame's border (a hole in a blob) to foreground.
fn fill_holes(mask: &mut [u8], stack: &mut Vec<u32>, w: usize, h: usize) {
    // 2 marks background reached from the border.
    stack.clear();
    let seed = |mask: &mut [u8], i: usize, stack: &mut Vec<u32>| {
        if mask[i] == 0 {
            mask[i] = 2;
            stack.push(i as u32);
        }
    };
    for x in 0..w {
        seed(mask, x, stack);
        seed(mask, (h - 1) * w + x, stack);
    }
    for y in 0..h {
        seed(mask, y * w, stack);
        seed(mask, y * w + w - 1, stack);
    }
    while let Some(i) = stack.pop() {
        let i = i as usize;
        let (x, y) = (i % w, i / w);
        if x > 0 {
            seed(mask, i - 1, stack);
        }
        if x + 1 < w {
            seed(mask, i + 1, stack);
        }
        if y > 0 {
            seed(mask, i - w, stack);
        }
        if y + 1 < h {
            seed(mask, i + w, stack);
        }
    }
    for m in mask.iter_mut() {
        *m = (*m != 2) as u8;
    }
}

/// 8-connected components of the mask with at least `min_area` pixels, each with its sub-pixel edge points:
/// the midpoints between a blob pixel and a 4-neighbour background pixel inside the frame (the frame's border is
/// not an edge of the ball, so a clipped ball is fitted on its visible rim only).
fn components(
    mask: &[u8],
    labels: &mut Vec<u32>,
    stack: &mut Vec<u32>,
    w: usize,
    h: usize,
    min_area: u32,
) -> Vec<Blob> {
    labels.clear();
    labels.resize(w * h, 0);
    let mut areas: Vec<u32> = vec![0];
    for start in 0..w * h {
        if mask[start] == 0 || labels[start] != 0 {
            continue;
        }
        let id = areas.len() as u32;
        let mut area = 0u32;
        labels[start] = id;
        stack.clear();
        stack.push(start as u32);
        while let Some(i) = stack.pop() {
            let i = i as usize;
            area += 1;
            let (x, y) = (i % w, i / w);
            for ny in y.saturating_sub(1)..=(y + 1).min(h - 1) {
                for nx in x.saturating_sub(1)..=(x + 1).min(w - 1) {
                    let j = ny * w + nx;
                    if mask[j] != 0 && labels[j] == 0 {
                        labels[j] = id;
                        stack.push(j as u32);
                    }
                }
            }
        }
        areas.push(area);
    }
    // Keep the big enough ones; collect their edge points.
    let mut index: Vec<u32> = vec![u32::MAX; areas.len()];
    let mut blobs = Vec::new();
    for (id, &area) in areas.iter().enumerate().skip(1) {
        if area >= min_area {
            index[id] = blobs.len() as u32;
            blobs.push(Blob { area, edge: Vec::new() });
        }
    }
    if blobs.is_empty() {
        return blobs;
    }
    for y in 0..h {
        for x in 0..w {
            let i = y * w + x;
            let id = labels[i] as usize;
            if id == 0 || index[id] == u32::MAX {
                continue;
            }
            let edge = &mut blobs[index[id] as usize].edge;
            let (fx, fy) = (x as f64, y as f64);
            if x > 0 && mask[i - 1] == 0 {
                edge.push([fx - 0.5, fy]);
            }
            if x + 1 < w && mask[i + 1] == 0 {
                edge.push([fx + 0.5, fy]);
            }
            if y > 0 && mask[i - w] == 0 {
                edge.push([fx, fy - 0.5]);
            }
            if y + 1 < h && mask[i + w] == 0 {
                edge.push([fx, fy + 0.5]);
            }
        }
    }
    blobs
}

/// Least-squares circle through points: an algebraic (Kasa) fit, refined by Gauss-Newton on the geometric
/// distance. Returns (cx, cy, r, rms radial error), or None if degenerate.
fn fit_circle(pts: &[[f64; 2]]) -> Option<(f64, f64, f64, f64)> {
    let n = pts.len() as f64;
    let (mx, my) = pts.iter().fold((0.0, 0.0), |(a, b), p| (a + p[0], b + p[1]));
    let (mx, my) = (mx / n, my / n);
    // Kasa in centred coordinates: minimise sum (u^2 + v^2 + D u + E v + F)^2.
    let (mut suu, mut svv, mut suv, mut su, mut sv) = (0.0, 0.0, 0.0, 0.0, 0.0);
    let (mut szu, mut szv, mut sz) = (0.0, 0.0, 0.0);
    for p in pts {
        let (u, v) = (p[0] - mx, p[1] - my);
        let z = u * u + v * v;
        suu += u * u;
        svv += v * v;
        suv += u * v;
        su += u;
        sv += v;
        szu += z * u;
        szv += z * v;
        sz += z;
    }
    let a = [[suu, suv, su], [suv, svv, sv], [su, sv, n]];
    let b = [-szu, -szv, -sz];
    let [d, e, f] = solve3(a, b)?;
    let (mut cx, mut cy) = (-d / 2.0, -e / 2.0);
    let r2 = cx * cx + cy * cy - f;
    if r2.is_nan() || r2 <= 0.0 {
        return None;
    }
    let mut r = r2.sqrt();
    // Gauss-Newton on sum (|p - c| - r)^2.
    for _ in 0..10 {
        let mut jtj = [[0.0; 3]; 3];
        let mut jtr = [0.0; 3];
        for p in pts {
            let (du, dv) = (p[0] - mx - cx, p[1] - my - cy);
            let dist = du.hypot(dv);
            if dist < 1e-12 {
                continue;
            }
            let res = dist - r;
            let j = [-du / dist, -dv / dist, -1.0];
            for k in 0..3 {
                jtr[k] += j[k] * res;
                for l in 0..3 {
                    jtj[k][l] += j[k] * j[l];
                }
            }
        }
        let Some(step) = solve3(jtj, [-jtr[0], -jtr[1], -jtr[2]]) else { break };
        cx += step[0];
        cy += step[1];
        r += step[2];
        if step.iter().all(|s| s.abs() < 1e-6) {
            break;
        }
    }
    if !(r > 0.0 && r.is_finite()) {
        return None;
    }
    let ss: f64 = pts.iter().map(|p| ((p[0] - mx - cx).hypot(p[1] - my - cy) - r).powi(2)).sum();
    Some((cx + mx, cy + my, r, (ss / n).sqrt()))
}

/// Solves a 3x3 linear system by Cramer's rule; None if (nearly) singular.
fn solve3(a: [[f64; 3]; 3], b: [f64; 3]) -> Option<[f64; 3]> {
    let det = |m: [[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det(a);
    let scale = a.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    if d.is_nan() || d.abs() <= 1e-12 * scale.powi(3) {
        return None;
    }
    let mut x = [0.0; 3];
    for (k, xk) in x.iter_mut().enumerate() {
        let mut m = a;
        for r in 0..3 {
            m[r][k] = b[r];
        }
        *xk = det(m) / d;
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// The area (in pixels) of the disc inside the frame `[-0.5, w - 0.5] x [-0.5, h - 0.5]`, by counting the
/// pixel centres inside it row by row.
fn disc_area_in_frame(cx: f64, cy: f64, r: f64, w: usize, h: usize) -> f64 {
    let y0 = (cy - r).ceil().max(0.0) as i64;
    let y1 = (cy + r).floor().min(h as f64 - 1.0) as i64;
    let mut n = 0i64;
    for y in y0..=y1 {
        let dy = y as f64 - cy;
        let half = (r * r - dy * dy).max(0.0).sqrt();
        let x0 = (cx - half).ceil().max(0.0) as i64;
        let x1 = (cx + half).floor().min(w as f64 - 1.0) as i64;
        n += (x1 - x0 + 1).max(0);
    }
    n as f64
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::Rgb;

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
