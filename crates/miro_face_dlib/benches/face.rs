//! Per-stage cost of the face side, one core: JPEG decode of a 640x360 camera frame, face
//! detection (rustface) per frame at 320x176 and 640x360, one recognition (dlib 5-point
//! landmarks + ResNet embedding), a whole `Vision` frame, model loading, and resident memory
//! with the models loaded. Prints its figures; needs scripts/fetch-models.sh.
//!
//!   cargo bench -p miro_face_dlib --bench face
//!
//! OpenBLAS reads OPENBLAS_NUM_THREADS when it loads, so the bench re-runs itself with it set to 1
//! if it is not. CPU time is read from /proc/self/stat to show the work stays on one core.

use std::hint::black_box;
use std::time::{Duration, Instant};

use image::RgbImage;
use miro_face_dlib::{find_models_dir, find_test_images_dir, DlibEncoder};
use miro_rl_core::time::{RosTime, WallTime};
use miro_vision::face::{decode_photo, DetectorConfig, FaceDetect, FaceDetector, FaceEncoder};
use miro_vision::frame::{decode_jpeg, encode_jpeg, FrameLimits};
use miro_vision::gallery::Gallery;
use miro_vision::pipeline::{Camera, Input, Vision, VisionConfig};

fn proc_status(key: &str) -> String {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| s.lines().find(|l| l.starts_with(key)).map(|l| l[key.len()..].trim().to_string()))
        .unwrap_or_else(|| "?".into())
}

/// User + system CPU time of this process, seconds (clock ticks of 10 ms).
fn cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let after = stat.rsplit_once(')').map(|(_, r)| r).unwrap_or("");
    let f: Vec<&str> = after.split_whitespace().collect();
    let ticks: f64 =
        f.get(11).and_then(|v| v.parse().ok()).unwrap_or(0.0) + f.get(12).and_then(|v| v.parse().ok()).unwrap_or(0.0);
    ticks / 100.0
}

struct Stats {
    median: Duration,
    p90: Duration,
    min: Duration,
    cpu_per_wall: f64,
}

fn measure(n: usize, mut f: impl FnMut()) -> Stats {
    f(); // warm-up
    let cpu0 = cpu_seconds();
    let t0 = Instant::now();
    let mut times: Vec<Duration> = (0..n)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed()
        })
        .collect();
    let wall = t0.elapsed().as_secs_f64();
    let cpu = cpu_seconds() - cpu0;
    times.sort();
    Stats { median: times[n / 2], p90: times[(n * 9) / 10], min: times[0], cpu_per_wall: cpu / wall }
}

fn print(name: &str, n: usize, s: &Stats) {
    println!(
        "{name:<52} median {:>8.2} ms  p90 {:>8.2} ms  min {:>8.2} ms  (n={n}, cpu/wall {:.2})",
        s.median.as_secs_f64() * 1e3,
        s.p90.as_secs_f64() * 1e3,
        s.min.as_secs_f64() * 1e3,
        s.cpu_per_wall
    );
}

/// `photo` scaled to fit a `w` x `h` grey frame, as a camera would show it.
fn letterbox(photo: &RgbImage, w: u32, h: u32) -> RgbImage {
    let s = (w as f32 / photo.width() as f32).min(h as f32 / photo.height() as f32);
    let (sw, sh) = ((photo.width() as f32 * s) as u32, (photo.height() as f32 * s) as u32);
    let small = image::imageops::resize(photo, sw, sh, image::imageops::FilterType::Triangle);
    let mut frame = RgbImage::from_pixel(w, h, image::Rgb([90, 90, 90]));
    image::imageops::overlay(&mut frame, &small, ((w - sw) / 2) as i64, ((h - sh) / 2) as i64);
    frame
}

fn main() {
    if std::env::var_os("OPENBLAS_NUM_THREADS").is_none() {
        let exe = std::env::current_exe().expect("own path");
        let status = std::process::Command::new(exe)
            .args(std::env::args_os().skip(1))
            .env("OPENBLAS_NUM_THREADS", "1")
            .status()
            .expect("re-run with OPENBLAS_NUM_THREADS=1");
        std::process::exit(status.code().unwrap_or(1));
    }
    if std::env::args().any(|a| a == "--list" || a.starts_with("--test")) {
        return; // `cargo test --benches` / `--list`: nothing to run
    }
    let images = find_test_images_dir().unwrap_or_else(|e| panic!("{e}"));
    let models = find_models_dir(None).unwrap_or_else(|e| panic!("{e}"));
    println!("face bench: OPENBLAS_NUM_THREADS={}", std::env::var("OPENBLAS_NUM_THREADS").unwrap_or_default());
    println!("before loading models: VmRSS {}, VmHWM {}", proc_status("VmRSS:"), proc_status("VmHWM:"));

    let t = Instant::now();
    let mut enc = DlibEncoder::open(&models).expect("models load");
    println!("load dlib models (5-point + ResNet): {:.0} ms", t.elapsed().as_secs_f64() * 1e3);
    let t = Instant::now();
    let mut det320 = FaceDetector::new(DetectorConfig { detect_width: 320, ..Default::default() });
    let mut det640 = FaceDetector::new(DetectorConfig { detect_width: 640, ..Default::default() });
    println!("build 2 rustface detectors (embedded model): {:.0} ms", t.elapsed().as_secs_f64() * 1e3);
    println!("after loading models: VmRSS {}, VmHWM {}", proc_status("VmRSS:"), proc_status("VmHWM:"));

    let photo = decode_photo(&std::fs::read(images.join("obama2.jpg")).unwrap()).unwrap();
    let f640 = letterbox(&photo, 640, 360);
    let f320 = letterbox(&photo, 320, 176);
    let jpeg640 = encode_jpeg(&f640, 80).unwrap();
    let jpeg320 = encode_jpeg(&f320, 80).unwrap();
    let limits = FrameLimits::default();
    let f640 = decode_jpeg(&jpeg640, &limits).unwrap();
    let f320 = decode_jpeg(&jpeg320, &limits).unwrap();
    println!(
        "frames: 640x360 JPEG q80 {} bytes, 320x176 {} bytes (obama2.jpg letterboxed)",
        jpeg640.len(),
        jpeg320.len()
    );

    let n = 50;
    print(
        "JPEG decode 640x360",
        n,
        &measure(n, || {
            black_box(decode_jpeg(black_box(&jpeg640), &limits).unwrap());
        }),
    );
    print(
        "JPEG decode 320x176",
        n,
        &measure(n, || {
            black_box(decode_jpeg(black_box(&jpeg320), &limits).unwrap());
        }),
    );
    let faces320 = det320.detect(&f320);
    let faces640 = det640.detect(&f640);
    let faces640_at320 = det320.detect(&f640);
    println!(
        "faces found: 320x176 frame {:?}; 640x360 at 640 {:?}; 640x360 at 320 {:?}",
        faces320.iter().map(|d| d.bbox.rounded()).collect::<Vec<_>>(),
        faces640.iter().map(|d| d.bbox.rounded()).collect::<Vec<_>>(),
        faces640_at320.iter().map(|d| d.bbox.rounded()).collect::<Vec<_>>()
    );
    print(
        "detect, 320x176 frame (grey, rustface)",
        n,
        &measure(n, || {
            black_box(det320.detect(black_box(&f320)));
        }),
    );
    print(
        "detect, 640x360 frame at 640 (grey, rustface)",
        n,
        &measure(n, || {
            black_box(det640.detect(black_box(&f640)));
        }),
    );
    print(
        "detect, 640x360 frame at 320 (grey, resize, rustface)",
        n,
        &measure(n, || {
            black_box(det320.detect(black_box(&f640)));
        }),
    );
    let mut empty = f640.clone();
    for p in empty.pixels_mut() {
        *p = image::Rgb([90, 90, 90]);
    }
    print(
        "detect, 640x360 frame at 320, no face",
        n,
        &measure(n, || {
            black_box(det320.detect(black_box(&empty)));
        }),
    );

    let face = faces640.first().expect("a face in the 640x360 frame").bbox;
    let n_enc = 20;
    print(
        "landmarks only (5-point), 640x360 frame",
        n_enc,
        &measure(n_enc, || {
            black_box(enc.landmarks(black_box(&f640), &face).unwrap());
        }),
    );
    print(
        "one recognition (landmarks + 128-d embedding)",
        n_enc,
        &measure(n_enc, || {
            black_box(enc.encode(black_box(&f640), &face).unwrap());
        }),
    );
    let big_face = det640.detect_photo(&photo)[0].bbox;
    print(
        &format!("one recognition, full photo {}x{}", photo.width(), photo.height()),
        n_enc,
        &measure(n_enc, || {
            black_box(enc.encode(black_box(&photo), &big_face).unwrap());
        }),
    );

    // Whole Vision frames: a face already confirmed (detection + tracking only) and a new face
    // every frame (detection + one recognition).
    let mut gallery = Gallery::new(&DlibEncoder::model_info());
    gallery.enroll("obama", vec![enc.encode(&f640, &face).unwrap()]).unwrap();
    let enc2 = DlibEncoder::open(&models).unwrap();
    let mut v = Vision::with_rustface(VisionConfig::default(), enc2, gallery).unwrap();
    let mut now = WallTime::from_secs(0.0);
    let stamp = |t: WallTime| RosTime::from_secs(t.secs());
    let mut out = Vec::new();
    print(
        "Vision frame 640x360 (detect at 320), confirmed track",
        n,
        &measure(n, || {
            now += 0.066;
            out.clear();
            v.handle(Input::Frame { camera: Camera::Left, stamp: stamp(now), image: f640.clone() }, now, &mut out);
        }),
    );
    print(
        "Vision frame 640x360, new track (1 recognition)",
        n_enc,
        &measure(n_enc, || {
            now += 10.0; // the old track is lost: the face is new again
            out.clear();
            v.handle(Input::Frame { camera: Camera::Left, stamp: stamp(now), image: f640.clone() }, now, &mut out);
        }),
    );
    println!("end: VmRSS {}, VmHWM {}", proc_status("VmRSS:"), proc_status("VmHWM:"));
}
