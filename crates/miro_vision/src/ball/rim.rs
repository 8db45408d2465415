//! The ball's rim refined on the image: sub-pixel points where the colour is half-way between the ball's and the
//! background's, and the contrast across the rim.

use image::RgbImage;

use super::mask::{hsv_in_range, rgb_to_hsv};
use super::BallConfig;

/// The ball's rim found along rays: sub-pixel points and the median colour contrast across it.
pub(super) struct Rim {
    pub(super) points: Vec<[f64; 2]>,
    pub(super) contrast: f64,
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

/// Whether a (sampled, continuous) colour is the ball's.
fn in_range(p: [f64; 3], c: &BallConfig) -> bool {
    let hsv = rgb_to_hsv(p[0].round() as u8, p[1].round() as u8, p[2].round() as u8);
    hsv_in_range(hsv, c.hsv_min, c.hsv_max)
}

/// Casts rays from the centre across the rim (from `r - d_in` to `r + d_out`): on each ray whose inner end has
/// the ball's colour and outer end does not, the rim is where the colour, projected on the line from the outer to
/// the inner colour, is half-way. The inner end stays close to the rim (1.5 px) because a ball's shading darkens
/// towards its limb, which would pull the half-way point inwards. Rays leaving the frame are skipped.
pub(super) fn refine_rim(img: &RgbImage, centre: [f64; 2], r: f64, c: &BallConfig) -> Option<Rim> {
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
                if best.is_none_or(|b| (s - r).abs() < (b - r).abs()) {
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
