//! Per-stage cost of the frame and ball code, one thread: `cargo bench -p miro_vision --bench vision`.
//! Prints the minimum, median and 90th percentile time per call over repeated runs (on a shared, loaded machine
//! the minimum is the best estimate of the cost itself). A Raspberry Pi 3B+ (32-bit ARM) is
//! about 10-20x slower than an x86 desktop core.
//!
//! Also compares the two ways to get a reduced-scale frame: a full zune-jpeg decode and a box average (what
//! `decode_jpeg_scaled` does), against jpeg-decoder 0.3's DCT-domain scaled decode.

use std::hint::black_box;
use std::time::Instant;

use image::RgbImage;
use miro_vision::ball::{BallConfig, BallDetector};
use miro_vision::frame::{box_downscale, decode_jpeg, decode_jpeg_scaled, encode_jpeg, scale_for, FrameLimits};
use miro_vision::synth::{prepare_photo, render, BallPlacement, FacePlacement, Scene};

fn time<T>(name: &str, iters: usize, mut f: impl FnMut() -> T) {
    for _ in 0..iters.div_ceil(10) {
        black_box(f());
    }
    let mut times: Vec<f64> = (0..iters)
        .map(|_| {
            let t = Instant::now();
            black_box(f());
            t.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    times.sort_by(|a, b| a.total_cmp(b));
    let (min, median) = (times[0], times[times.len() / 2]);
    let p90 = times[times.len() * 9 / 10];
    println!("{name:<58} min {min:>7.3} ms  median {median:>7.3} ms  p90 {p90:>7.3} ms  ({iters} runs)");
}

/// A face-like photo for the scenes: a real test photo if one is in the cache (shrunk once to 400 px tall, as
/// the mock does at load), else a rendered stand-in.
fn photo() -> RgbImage {
    let dir = std::env::var_os("MIRO_RL_TEST_IMAGES")
        .map(std::path::PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| std::path::PathBuf::from(h).join(".cache/miro_rl/test_images")));
    if let Some(img) = dir.and_then(|d| image::open(d.join("obama.jpg")).ok()) {
        let img = img.to_rgb8();
        let t = Instant::now();
        let small = prepare_photo(&img, 400);
        println!(
            "prepare_photo {}x{} -> {}x{} (once per photo): {:.1} ms",
            img.width(),
            img.height(),
            small.width(),
            small.height(),
            t.elapsed().as_secs_f64() * 1e3
        );
        return small;
    }
    RgbImage::from_fn(300, 400, |x, y| image::Rgb([(150 + x % 50) as u8, (110 + y % 40) as u8, 90]))
}

fn scene<'a>(w: u32, h: u32, photo: &'a RgbImage, ball: bool) -> Scene<'a> {
    let (fw, fh) = (w as f32, h as f32);
    Scene {
        faces: vec![FacePlacement { photo, centre: [fw * 0.4, fh * 0.5], height: fh * 0.7 }],
        balls: if ball { vec![BallPlacement::blue([fw * 0.78, fh * 0.7], fh * 0.07)] } else { vec![] },
        ..Scene::new(w, h)
    }
}

fn main() {
    let lim = FrameLimits::default();
    let photo = photo();
    let quality = 80;
    let frames: Vec<(u32, u32, Vec<u8>)> = [(320u32, 176u32), (640, 360), (1280, 720)]
        .into_iter()
        .map(|(w, h)| (w, h, encode_jpeg(&render(&scene(w, h, &photo, true)), quality).unwrap()))
        .collect();
    println!("JPEG frames at quality {quality}: {:?} bytes", frames.iter().map(|f| f.2.len()).collect::<Vec<_>>());

    println!("-- decode");
    for (w, h, bytes) in &frames {
        let n = if *w >= 1280 { 60 } else { 200 };
        time(&format!("decode_jpeg {w}x{h} (zune-jpeg)"), n, || decode_jpeg(bytes, &lim).unwrap());
        if *w >= 640 {
            let target = 320;
            time(&format!("decode_jpeg_scaled {w}x{h} -> width {target} (checks + DCT)"), n, || {
                decode_jpeg_scaled(bytes, &lim, target).unwrap()
            });
            let factor = scale_for(*w, target);
            time(&format!("decode_jpeg + box_downscale {w}x{h} -> width {target}"), n, || {
                box_downscale(&decode_jpeg(bytes, &lim).unwrap(), factor)
            });
            time(&format!("jpeg-decoder 0.3 {w}x{h} full"), n, || {
                let mut d = jpeg_decoder::Decoder::new(&bytes[..]);
                d.decode().unwrap()
            });
            time(&format!("jpeg-decoder 0.3 {w}x{h} DCT-scaled -> width {target}"), n, || {
                let mut d = jpeg_decoder::Decoder::new(&bytes[..]);
                d.read_info().unwrap();
                d.scale(target as u16, (target * h / w) as u16).unwrap();
                d.decode().unwrap()
            });
        }
    }

    println!("-- ball detection (frame with a face and a ball / with a face only)");
    for (w, h) in [(320u32, 176u32), (640, 360), (1280, 720)] {
        for ball in [true, false] {
            let img = decode_jpeg(&encode_jpeg(&render(&scene(w, h, &photo, ball)), quality).unwrap(), &lim).unwrap();
            let mut det = BallDetector::new(BallConfig::default());
            let what = if ball { "face + ball" } else { "face, no ball" };
            let seen = det.detect(&img).is_some();
            assert_eq!(seen, ball, "{w}x{h} {what}");
            time(&format!("BallDetector::detect {w}x{h} ({what})"), 200, || det.detect(&img));
        }
    }

    println!("-- mock camera: render + encode per frame");
    for (w, h) in [(320u32, 176u32), (640, 360)] {
        let s = scene(w, h, &photo, true);
        time(&format!("render {w}x{h} (background, face, ball)"), 100, || render(&s));
        let img = render(&s);
        time(&format!("encode_jpeg {w}x{h} q{quality}"), 100, || encode_jpeg(&img, quality).unwrap());
        time(&format!("render + encode_jpeg {w}x{h}"), 100, || encode_jpeg(&render(&s), quality).unwrap());
    }
    println!("(mock budget at 640x360, 2 cameras x 15 fps: 30 frames/s, i.e. 33 ms per frame on one core)");
}
