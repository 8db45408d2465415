//! Synthetic camera frames for the mock robot and the tests: a textured background (gradients, seeded
//! smooth noise and grain), face photos scaled and pasted (bilinear), and balls drawn as shaded discs
//! (antialiased rim, diffuse shading from the upper left, a specular highlight).
//!
//! Deterministic: the same [`Scene`] always renders the same pixels (the only randomness is the
//! background's `seed`, hashed per pixel; no global RNG, no clock).

use image::{Rgb, RgbImage};

/// The background: a four-corner colour gradient, smooth blotches (value noise on a `blotch_px` grid) of
/// amplitude `blotch` and per-pixel grain of amplitude `grain` (both in 0..=255 units), all seeded.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Background {
    pub seed: u64,
    /// Colours at the top-left, top-right, bottom-left and bottom-right corners.
    pub corners: [[u8; 3]; 4],
    pub blotch: f32,
    pub blotch_px: f32,
    pub grain: f32,
}

impl Default for Background {
    /// A beige room wall, lighter at the top.
    fn default() -> Self {
        Background {
            seed: 1,
            corners: [[196, 186, 168], [180, 172, 160], [132, 118, 100], [150, 136, 118]],
            blotch: 24.0,
            blotch_px: 40.0,
            grain: 6.0,
        }
    }
}

/// A photo pasted into the frame, scaled (aspect kept) to `height` pixels tall, centred at `centre`.
#[derive(Debug, Clone, Copy)]
pub struct FacePlacement<'a> {
    pub photo: &'a RgbImage,
    pub centre: [f32; 2],
    pub height: f32,
}

/// A ball: centre and radius in pixels (pixel centres at integers), base colour.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BallPlacement {
    pub centre: [f32; 2],
    pub radius: f32,
    pub colour: [u8; 3],
}

impl BallPlacement {
    /// MiRo's toy ball: a saturated blue.
    pub const BLUE: [u8; 3] = [30, 80, 225];

    pub fn blue(centre: [f32; 2], radius: f32) -> Self {
        BallPlacement { centre, radius, colour: Self::BLUE }
    }
}

/// What to draw, back to front: background, faces, balls.
#[derive(Debug, Clone, Default)]
pub struct Scene<'a> {
    pub width: u32,
    pub height: u32,
    pub background: Background,
    pub faces: Vec<FacePlacement<'a>>,
    pub balls: Vec<BallPlacement>,
}

impl<'a> Scene<'a> {
    pub fn new(width: u32, height: u32) -> Self {
        Scene { width, height, ..Scene::default() }
    }
}

/// Renders a scene.
pub fn render(scene: &Scene) -> RgbImage {
    let mut img = RgbImage::new(scene.width, scene.height);
    draw_background(&mut img, &scene.background);
    for face in &scene.faces {
        paste_photo(&mut img, face);
    }
    for ball in &scene.balls {
        draw_ball(&mut img, ball);
    }
    img
}

/// splitmix64: a well-mixed 64-bit hash.
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A hash of (seed, a, b) as a float in [-1, 1).
fn noise(seed: u64, a: u64, b: u64) -> f32 {
    let h = mix(seed ^ mix(a.wrapping_mul(0x1_0000_0001) ^ b.wrapping_shl(20) ^ b));
    (h >> 40) as f32 / (1u64 << 23) as f32 - 1.0
}

fn draw_background(img: &mut RgbImage, bg: &Background) {
    let (w, h) = img.dimensions();
    let (wu, hu) = (w as usize, h as usize);
    let cell = bg.blotch_px.max(2.0);
    let gw = (w as f32 / cell).ceil() as usize + 2;
    let gh = (h as f32 / cell).ceil() as usize + 2;
    // Value-noise grid: one value per node for brightness and one for a slight warm/cool shift.
    let grid: Vec<[f32; 2]> =
        (0..gw * gh).map(|i| [noise(bg.seed, i as u64, 1), noise(bg.seed, i as u64, 2)]).collect();
    let c = bg.corners.map(|c| c.map(|v| v as f32));
    let fw = (w.max(2) - 1) as f32;
    let fh = (h.max(2) - 1) as f32;
    let smooth = |t: f32| t * t * (3.0 - 2.0 * t);
    // Per column: grid index and weight, and the left-right gradient weight.
    let cols: Vec<(usize, f32, f32)> = (0..wu)
        .map(|x| {
            let gx = x as f32 / cell;
            (gx as usize, smooth(gx.fract()), x as f32 / fw)
        })
        .collect();
    let grain_seed = bg.seed ^ 0xA5A5;
    let buf: &mut [u8] = img;
    for y in 0..hu {
        let v = y as f32 / fh;
        let gy = y as f32 / cell;
        let (iy, ty) = (gy as usize, smooth(gy.fract()));
        let (row0, row1) = (&grid[iy * gw..(iy + 1) * gw], &grid[(iy + 1) * gw..(iy + 2) * gw]);
        let left: [f32; 3] = std::array::from_fn(|k| c[0][k] * (1.0 - v) + c[2][k] * v);
        let right: [f32; 3] = std::array::from_fn(|k| c[1][k] * (1.0 - v) + c[3][k] * v);
        let out = &mut buf[y * wu * 3..(y + 1) * wu * 3];
        for (x, &(ix, tx, u)) in cols.iter().enumerate() {
            let blob = |k: usize| {
                let top = row0[ix][k] * (1.0 - tx) + row0[ix + 1][k] * tx;
                let bot = row1[ix][k] * (1.0 - tx) + row1[ix + 1][k] * tx;
                top * (1.0 - ty) + bot * ty
            };
            let bright = blob(0) * bg.blotch + noise(grain_seed, x as u64, y as u64) * bg.grain;
            let shift = blob(1) * bg.blotch / 3.0;
            let px = &mut out[x * 3..x * 3 + 3];
            for k in 0..3 {
                let base = left[k] * (1.0 - u) + right[k] * u;
                // Warm or cool: red up and blue down, or the reverse.
                let warm = [shift, 0.0, -shift][k];
                px[k] = (base + bright + warm).round().clamp(0.0, 255.0) as u8;
            }
        }
    }
}

/// Bilinear sample of a photo at continuous pixel coordinates (pixel centres at integers), edges clamped.
fn bilinear(photo: &RgbImage, x: f32, y: f32) -> [f32; 3] {
    let (w, h) = photo.dimensions();
    let x = x.clamp(0.0, (w - 1) as f32);
    let y = y.clamp(0.0, (h - 1) as f32);
    let (x0, y0) = (x as usize, y as usize);
    let (x1, y1) = ((x0 + 1).min(w as usize - 1), (y0 + 1).min(h as usize - 1));
    let (tx, ty) = (x - x0 as f32, y - y0 as f32);
    let raw: &[u8] = photo.as_raw();
    let stride = w as usize * 3;
    let p = |x: usize, y: usize, k: usize| raw[y * stride + x * 3 + k] as f32;
    std::array::from_fn(|k| {
        (p(x0, y0, k) * (1.0 - tx) + p(x1, y0, k) * tx) * (1.0 - ty)
            + (p(x0, y1, k) * (1.0 - tx) + p(x1, y1, k) * tx) * ty
    })
}

/// Shrinks a photo (box average by an integer factor) so that it is at most `max_height` tall: render once per
/// photo before pasting it many times, so that pasting a large photo small is cheap and does not alias.
pub fn prepare_photo(photo: &RgbImage, max_height: u32) -> RgbImage {
    let factor = photo.height().div_ceil(max_height.max(1));
    if factor <= 1 {
        photo.clone()
    } else {
        crate::frame::box_downscale(photo, factor)
    }
}

fn paste_photo(img: &mut RgbImage, face: &FacePlacement) {
    let (pw, ph) = face.photo.dimensions();
    if pw == 0 || ph == 0 || face.height.is_nan() || face.height <= 0.0 || !face.centre.iter().all(|c| c.is_finite()) {
        return;
    }
    let scale = face.height / ph as f32; // frame px per photo px
    let out_w = pw as f32 * scale;
    let x0 = face.centre[0] - out_w / 2.0;
    let y0 = face.centre[1] - face.height / 2.0;
    let (w, h) = img.dimensions();
    let xs = (x0.floor().max(0.0) as u32).min(w);
    let xe = ((x0 + out_w).ceil().max(0.0) as u32).min(w);
    let ys = (y0.floor().max(0.0) as u32).min(h);
    let ye = ((y0 + face.height).ceil().max(0.0) as u32).min(h);
    // Shrinking by more than 1.5x: average 2x2 bilinear taps (a cheap prefilter; see `prepare_photo` for more).
    let taps: u32 = if scale < 1.0 / 1.5 { 2 } else { 1 };
    let off = |k: u32| ((k as f32 + 0.5) / taps as f32 - 0.5) / scale;
    let n = (taps * taps) as f32;
    let stride = w as usize * 3;
    let buf: &mut [u8] = img;
    for y in ys..ye {
        let fy = (y as f32 + 0.5 - y0) / scale - 0.5;
        if fy < -0.5 || fy > ph as f32 - 0.5 {
            continue;
        }
        for x in xs..xe {
            // The frame pixel's centre in photo coordinates.
            let fx = (x as f32 + 0.5 - x0) / scale - 0.5;
            if fx < -0.5 || fx > pw as f32 - 0.5 {
                continue;
            }
            let mut acc = [0.0f32; 3];
            for j in 0..taps {
                for i in 0..taps {
                    let s = bilinear(face.photo, fx + off(i), fy + off(j));
                    for k in 0..3 {
                        acc[k] += s[k];
                    }
                }
            }
            let o = y as usize * stride + x as usize * 3;
            for k in 0..3 {
                buf[o + k] = (acc[k] / n).round().clamp(0.0, 255.0) as u8;
            }
        }
    }
}

fn draw_ball(img: &mut RgbImage, ball: &BallPlacement) {
    let r = ball.radius;
    if r.is_nan() || r <= 0.0 || !ball.centre.iter().all(|c| c.is_finite()) {
        return;
    }
    let [cx, cy] = ball.centre;
    let (w, h) = img.dimensions();
    let xs = ((cx - r - 1.0).floor().max(0.0) as u32).min(w);
    let xe = ((cx + r + 2.0).ceil().max(0.0) as u32).min(w);
    let ys = ((cy - r - 1.0).floor().max(0.0) as u32).min(h);
    let ye = ((cy + r + 2.0).ceil().max(0.0) as u32).min(h);
    // Light from the upper left and in front; Blinn-Phong with the viewer along +z.
    let l = normalise([-0.45, -0.55, 0.70]);
    let hv = normalise([l[0], l[1], l[2] + 1.0]);
    let base = ball.colour.map(|v| v as f32);
    for y in ys..ye {
        for x in xs..xe {
            let (dx, dy) = (x as f32 - cx, y as f32 - cy);
            let d = dx.hypot(dy);
            let cover = (r - d + 0.5).clamp(0.0, 1.0);
            if cover <= 0.0 {
                continue;
            }
            // Surface normal of the sphere under this pixel (clamped to the rim).
            let (nx, ny) = if d < r { (dx / r, dy / r) } else { (dx / d.max(1e-6), dy / d.max(1e-6)) };
            let nz = (1.0 - nx * nx - ny * ny).max(0.0).sqrt();
            let diffuse = (nx * l[0] + ny * l[1] + nz * l[2]).max(0.0);
            let spec = (nx * hv[0] + ny * hv[1] + nz * hv[2]).max(0.0).powi(40);
            let shade = 0.5 + 0.6 * diffuse;
            let under = img.get_pixel(x, y).0;
            let mut px = [0u8; 3];
            for k in 0..3 {
                let lit = (base[k] * shade + 255.0 * 0.85 * spec).min(255.0);
                px[k] = (lit * cover + under[k] as f32 * (1.0 - cover)).round().clamp(0.0, 255.0) as u8;
            }
            img.put_pixel(x, y, Rgb(px));
        }
    }
}

fn normalise(v: [f32; 3]) -> [f32; 3] {
    let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    v.map(|c| c / n)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deterministic_and_textured() {
        let scene = Scene { balls: vec![BallPlacement::blue([100.0, 60.0], 20.0)], ..Scene::new(320, 176) };
        let a = render(&scene);
        assert_eq!(a, render(&scene));
        // Another seed changes the background only.
        let other = Scene { background: Background { seed: 2, ..Background::default() }, ..scene.clone() };
        let b = render(&other);
        assert_ne!(a.get_pixel(300, 170), b.get_pixel(300, 170));
        assert_eq!(a.get_pixel(100, 60), b.get_pixel(100, 60));
        // Not flat: many distinct values in a row of the background.
        let mut vals: Vec<u8> = (0..320).map(|x| a.get_pixel(x, 150)[0]).collect();
        vals.sort_unstable();
        vals.dedup();
        assert!(vals.len() > 20, "{}", vals.len());
    }

    #[test]
    fn ball_is_shaded_blue_with_a_highlight() {
        let img = render(&Scene { balls: vec![BallPlacement::blue([80.0, 80.0], 30.0)], ..Scene::new(160, 160) });
        let centre = img.get_pixel(80, 80).0;
        assert!(centre[2] > 150 && centre[2] > centre[0] + 80, "{centre:?}");
        // Lit upper left, darker lower right, a near-white highlight in between.
        let ul = img.get_pixel(68, 66).0;
        let lr = img.get_pixel(98, 98).0;
        assert!(ul.iter().map(|&v| v as u32).sum::<u32>() > lr.iter().map(|&v| v as u32).sum::<u32>());
        let brightest =
            (50..110).flat_map(|y| (50..110).map(move |x| (x, y))).map(|(x, y)| img.get_pixel(x, y)[0]).max();
        assert!(brightest.unwrap() > 200);
        // The rim is antialiased: a pixel half-way across the edge is a blend.
        let edge = img.get_pixel(110, 80).0; // d = 30: cover 0.5
        assert!(edge[2] < centre[2] && edge[0] > 40, "{edge:?}");
    }

    #[test]
    fn photo_is_scaled_and_clipped() {
        let photo = RgbImage::from_fn(40, 80, |x, _| if x < 20 { Rgb([255, 0, 0]) } else { Rgb([0, 255, 0]) });
        let img = render(&Scene {
            faces: vec![FacePlacement { photo: &photo, centre: [10.0, 50.0], height: 40.0 }],
            ..Scene::new(100, 100)
        });
        // 20 px wide, 40 high, centred at (10, 50): x 0..20, y 30..70; left half red, right half green.
        assert_eq!(img.get_pixel(4, 50).0, [255, 0, 0]);
        assert_eq!(img.get_pixel(15, 50).0, [0, 255, 0]);
        assert_ne!(img.get_pixel(15, 25).0, [0, 255, 0]);
        assert_ne!(img.get_pixel(25, 50).0, [0, 255, 0]);
        // Off-frame and degenerate placements draw nothing and do not panic.
        let _ = render(&Scene {
            faces: vec![FacePlacement { photo: &photo, centre: [-500.0, 50.0], height: 40.0 }],
            balls: vec![BallPlacement::blue([f32::NAN, 0.0], 5.0), BallPlacement::blue([1e9, 1e9], 5.0)],
            ..Scene::new(10, 10)
        });
    }
}
