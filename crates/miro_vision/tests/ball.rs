//! The ball detector on rendered frames (through JPEG, as the robot sends them), on backgrounds and face
//! photos without a ball, and on a real photograph (OpenCV's `smarties.png`, see testdata/README.md).

use image::RgbImage;
use miro_vision::ball::{BallConfig, BallDetector, BallPercept, BallSighting};
use miro_vision::camera::{CameraModel, BALL_DIAMETER_M};
use miro_vision::frame::{decode_jpeg, encode_jpeg, FrameLimits};
use miro_vision::synth::{render, Background, BallPlacement, FacePlacement, Scene};

/// Renders, encodes as JPEG at `quality` and decodes again.
fn through_jpeg(scene: &Scene, quality: u8) -> RgbImage {
    decode_jpeg(&encode_jpeg(&render(scene), quality).unwrap(), &FrameLimits::default()).unwrap()
}

fn background(seed: u64) -> Background {
    // A few rooms: beige, grey-blue, greenish, dark; all textured.
    let rooms = [
        Background::default().corners,
        [[150, 160, 175], [120, 130, 150], [90, 95, 110], [140, 145, 160]],
        [[120, 140, 110], [160, 170, 140], [80, 90, 70], [110, 120, 100]],
        [[60, 55, 50], [90, 80, 70], [40, 38, 35], [70, 60, 50]],
    ];
    Background { seed, corners: rooms[(seed % 4) as usize], ..Background::default() }
}

fn check(s: Option<BallSighting>, centre: [f32; 2], radius: f32, what: &str) -> BallSighting {
    let s = s.unwrap_or_else(|| panic!("{what}: no ball found"));
    let dc = (s.centre[0] - centre[0]).hypot(s.centre[1] - centre[1]);
    assert!(dc <= 2.0, "{what}: centre {:?} is {dc:.2} px from {centre:?}", s.centre);
    let dr = (s.radius - radius).abs() / radius;
    assert!(dr <= 0.10, "{what}: radius {} vs {radius} ({:.1} %)", s.radius, dr * 100.0);
    s
}

#[test]
fn sweep_of_positions_and_sizes() {
    let mut det = BallDetector::new(BallConfig::default());
    let (mut n, mut worst_c, mut worst_r) = (0, 0.0f32, 0.0f32);
    for (w, h) in [(640u32, 360u32), (320, 176)] {
        for (k, &r) in [6.0f32, 8.0, 11.0, 16.0, 24.0, 35.0, 48.0, 60.0].iter().enumerate() {
            if r > h as f32 / 2.0 - 2.0 {
                continue;
            }
            // Positions: centre, quarters and hugging each edge (ball fully inside), with sub-pixel offsets.
            let (lo_x, hi_x) = (r + 1.5, w as f32 - r - 2.5);
            let (lo_y, hi_y) = (r + 1.5, h as f32 - r - 2.5);
            let xs = [lo_x, w as f32 * 0.25 + 0.3, w as f32 * 0.5 - 0.4, w as f32 * 0.75 + 0.7, hi_x];
            let ys = [lo_y, h as f32 * 0.5 + 0.2, hi_y];
            for (i, &x) in xs.iter().enumerate() {
                for (j, &y) in ys.iter().enumerate() {
                    let seed = (k * 31 + i * 7 + j) as u64;
                    let scene = Scene {
                        background: background(seed),
                        balls: vec![BallPlacement::blue([x, y], r)],
                        ..Scene::new(w, h)
                    };
                    let img = through_jpeg(&scene, if seed.is_multiple_of(2) { 80 } else { 60 });
                    let what = format!("{w}x{h} r={r} at ({x}, {y})");
                    let s = check(det.detect(&img), [x, y], r, &what);
                    if (s.radius - r).abs() / r > 0.05 || (s.centre[0] - x).hypot(s.centre[1] - y) > 1.0 {
                        println!("{what}: {s:?}");
                    }
                    worst_c = worst_c.max((s.centre[0] - x).hypot(s.centre[1] - y));
                    worst_r = worst_r.max((s.radius - r).abs() / r);
                    n += 1;
                }
            }
        }
    }
    println!("{n} frames: worst centre error {worst_c:.2} px, worst radius error {:.1} %", worst_r * 100.0);
    assert!(n > 60);
}

#[test]
fn half_scale_decode_then_detect() {
    // The Pi path: decode 640x360 at 1/2 in the DCT domain, detect on 320x180, report in full-frame pixels.
    let mut det = BallDetector::new(BallConfig::default());
    let mut n = 0;
    for (k, &r) in [12.0f32, 16.0, 24.0, 40.0, 60.0].iter().enumerate() {
        for (i, &(x, y)) in
            [(100.3f32, 80.6f32), (320.0, 180.0), (560.7, 290.2), (r + 2.0, 360.0 - r - 3.0)].iter().enumerate()
        {
            let scene = Scene {
                background: background((k * 4 + i) as u64),
                balls: vec![BallPlacement::blue([x, y], r)],
                ..Scene::new(640, 360)
            };
            let bytes = encode_jpeg(&render(&scene), 70).unwrap();
            let (half, scale) = miro_vision::frame::decode_jpeg_scaled(&bytes, &FrameLimits::default(), 320).unwrap();
            assert_eq!((half.width(), scale), (320, 2));
            check(det.detect_scaled(&half, scale), [x, y], r, &format!("half scale r={r} at ({x}, {y})"));
            n += 1;
        }
    }
    assert_eq!(n, 20);
}

#[test]
fn clipped_balls() {
    let mut det = BallDetector::new(BallConfig::default());
    let (w, h) = (640u32, 360u32);
    for r in [10.0f32, 25.0, 50.0] {
        // Centre inside the frame, the ball cut by the left, right, top or bottom edge (half to 3/4 visible).
        for frac in [0.0f32, 0.5] {
            let cut = r * frac; // how far the centre is inside the edge
            for (x, y) in [(cut, 180.0), (w as f32 - 1.0 - cut, 170.0), (320.0, cut), (300.0, h as f32 - 1.0 - cut)] {
                let scene = Scene { balls: vec![BallPlacement::blue([x, y], r)], ..Scene::new(w, h) };
                let img = through_jpeg(&scene, 80);
                let s = check(det.detect(&img), [x, y], r, &format!("clipped r={r} at ({x}, {y})"));
                assert!(s.visible < 0.9, "{s:?}");
            }
        }
        // Mostly outside (centre 0.6 r beyond the edge, about 20 % visible): not reported.
        let scene = Scene { balls: vec![BallPlacement::blue([-0.6 * r, 180.0], r)], ..Scene::new(w, h) };
        assert_eq!(det.detect(&through_jpeg(&scene, 80)), None, "r={r} mostly outside");
    }
}

#[test]
fn largest_of_two_balls_and_other_colours_ignored() {
    let mut det = BallDetector::new(BallConfig::default());
    let scene = Scene {
        balls: vec![
            BallPlacement::blue([100.0, 100.0], 15.0),
            BallPlacement::blue([400.0, 200.0], 30.0),
            BallPlacement { centre: [250.0, 250.0], radius: 50.0, colour: [220, 40, 30] },
            BallPlacement { centre: [550.0, 90.0], radius: 40.0, colour: [40, 200, 60] },
        ],
        ..Scene::new(640, 360)
    };
    check(det.detect(&through_jpeg(&scene, 70)), [400.0, 200.0], 30.0, "two balls");
}

#[test]
fn range_from_rendered_balls() {
    // A ball at known positions in the camera frame, drawn where and as big as the camera model says.
    let mut det = BallDetector::new(BallConfig::default());
    let mut worst = 0.0f64;
    for (w, h) in [(640u32, 360u32), (320, 176)] {
        let cam = CameraModel::miro_e(w, h);
        for dist in [0.15, 0.25, 0.4, 0.6, 0.8] {
            for (bearing, elev) in [(0.0f64, 0.0f64), (0.5, 0.1), (-0.7, -0.2), (0.2, 0.35)] {
                let p = [dist * elev.cos() * bearing.cos(), dist * elev.cos() * bearing.sin(), dist * elev.sin()];
                let (centre, r) = cam.project_ball(p, BALL_DIAMETER_M).unwrap();
                if r < 6.0 {
                    continue;
                }
                let c = [centre[0] as f32, centre[1] as f32];
                let scene = Scene { balls: vec![BallPlacement::blue(c, r as f32)], ..Scene::new(w, h) };
                let s = check(det.detect(&through_jpeg(&scene, 80)), c, r as f32, &format!("{w}x{h} {dist} m"));
                let pc = BallPercept::new(s, &cam, BALL_DIAMETER_M).unwrap();
                let err = (pc.range - dist).abs() / dist;
                worst = worst.max(err);
                assert!(
                    err < 0.05,
                    "{w}x{h} at {dist} m, bearing {bearing}: range {:.3} ({:.1} %)",
                    pc.range,
                    err * 100.0
                );
                assert!((pc.bearing - bearing).abs() < 0.02 && (pc.elevation - elev).abs() < 0.02, "{pc:?}");
            }
        }
    }
    println!("worst range error {:.1} %", worst * 100.0);
}

#[test]
fn no_ball_in_backgrounds() {
    let mut det = BallDetector::new(BallConfig::default());
    for seed in 0..40 {
        for (w, h) in [(640, 360), (320, 176)] {
            let mut bg = background(seed);
            bg.blotch = 20.0 + (seed % 5) as f32 * 10.0;
            bg.grain = 4.0 + (seed % 3) as f32 * 6.0;
            let img = through_jpeg(&Scene { background: bg, ..Scene::new(w, h) }, 70);
            assert_eq!(det.detect(&img), None, "seed {seed} {w}x{h}");
        }
    }
    // A saturated blue wall half the frame (a shirt, a poster edge): big and not round.
    for seed in 0..10 {
        let mut bg = background(seed);
        bg.corners[1] = [20, 60, 200];
        bg.corners[3] = [30, 70, 190];
        let img = through_jpeg(&Scene { background: bg, ..Scene::new(640, 360) }, 70);
        assert_eq!(det.detect(&img), None, "blue wall, seed {seed}");
    }
}

/// Where the face test photos are (scripts/fetch-models.sh puts them there).
fn test_images() -> Option<std::path::PathBuf> {
    let dir = std::env::var_os("MIRO_RL_TEST_IMAGES").map(std::path::PathBuf::from).or_else(|| {
        let cache = std::env::var_os("MIRO_RL_CACHE").map(std::path::PathBuf::from).or_else(|| {
            std::env::var_os("XDG_CACHE_HOME")
                .map(|c| std::path::PathBuf::from(c).join("miro_rl"))
                .or_else(|| std::env::var_os("HOME").map(|h| std::path::PathBuf::from(h).join(".cache/miro_rl")))
        })?;
        Some(cache.join("test_images"))
    })?;
    dir.is_dir().then_some(dir)
}

#[test]
fn no_ball_in_face_photos() {
    let Some(dir) = test_images() else {
        assert!(std::env::var_os("MIRO_RL_TEST_IMAGES").is_none(), "MIRO_RL_TEST_IMAGES is set but missing");
        eprintln!("no test photos (run scripts/fetch-models.sh): only rendered frames checked");
        return;
    };
    let mut det = BallDetector::new(BallConfig::default());
    let mut seen = 0;
    for name in ["obama.jpg", "obama2.jpg", "obama3.jpg", "biden.jpg", "messi5.jpg", "astronaut.png"] {
        let path = dir.join(name);
        let Ok(photo) = image::open(&path) else { continue };
        let photo = photo.to_rgb8();
        seen += 1;
        // The photo itself, and the photo pasted as a face into a mock frame at three sizes.
        assert_eq!(det.detect(&photo), None, "{name}");
        for (k, height) in [100.0f32, 200.0, 340.0].into_iter().enumerate() {
            let scene = Scene {
                background: background(k as u64),
                faces: vec![FacePlacement { photo: &photo, centre: [320.0 + 60.0 * k as f32, 180.0], height }],
                ..Scene::new(640, 360)
            };
            assert_eq!(det.detect(&through_jpeg(&scene, 70)), None, "{name} pasted at {height} px");
        }
    }
    assert!(seen >= 4, "only {seen} test photos in {}", dir.display());
}

#[test]
fn face_and_ball_together() {
    let Some(dir) = test_images() else { return };
    let Ok(photo) = image::open(dir.join("obama.jpg")) else { return };
    let photo = photo.to_rgb8();
    let mut det = BallDetector::new(BallConfig::default());
    let scene = Scene {
        faces: vec![FacePlacement { photo: &photo, centre: [300.0, 170.0], height: 300.0 }],
        balls: vec![BallPlacement::blue([520.0, 280.0], 22.0)],
        ..Scene::new(640, 360)
    };
    check(det.detect(&through_jpeg(&scene, 70)), [520.0, 280.0], 22.0, "ball beside a face");
}

/// Whites out a found ball so that the next search finds another.
fn erase(img: &mut RgbImage, s: &BallSighting) {
    for y in 0..img.height() {
        for x in 0..img.width() {
            if (x as f32 - s.centre[0]).hypot(y as f32 - s.centre[1]) < s.radius + 3.0 {
                img.put_pixel(x, y, image::Rgb([255, 255, 255]));
            }
        }
    }
}

/// Finds up to `n` balls, largest first, erasing each.
fn find_all(det: &mut BallDetector, img: &RgbImage, n: usize) -> Vec<BallSighting> {
    let mut img = img.clone();
    let mut found = Vec::new();
    while found.len() < n {
        let Some(s) = det.detect(&img) else { break };
        erase(&mut img, &s);
        found.push(s);
    }
    found
}

/// The real photograph: OpenCV's smarties.png (413x356), sugar-coated chocolates on white. Three are blue and
/// two green ones lie whole in the frame, each about 27 px in radius; the centres below were read off the image
/// by hand (to about 2 px).
#[test]
fn real_photo_of_blue_balls() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/testdata/smarties.png");
    let img = image::open(path).unwrap().to_rgb8();
    let near = |s: &BallSighting, c: [f32; 2]| (s.centre[0] - c[0]).hypot(s.centre[1] - c[1]) < 3.0;
    for (colour, cfg, centres) in [
        ("blue", BallConfig::default(), vec![[377.0f32, 81.0], [347.0, 237.0], [294.0, 320.0]]),
        (
            "green",
            BallConfig { hsv_min: [40, 80, 80], hsv_max: [80, 255, 255], ..BallConfig::default() },
            vec![[268.0, 117.0], [387.0, 170.0]],
        ),
    ] {
        let mut det = BallDetector::new(cfg);
        let found = find_all(&mut det, &img, 5);
        println!("{colour}: {found:?}");
        assert_eq!(found.len(), centres.len(), "{colour}: {found:?}");
        for c in &centres {
            let s = found.iter().find(|s| near(s, *c)).unwrap_or_else(|| panic!("{colour} at {c:?}: {found:?}"));
            assert!((24.0..31.0).contains(&s.radius), "{s:?}");
        }
        // Through JPEG, as the robot would send it: the same first ball.
        let jpeg = decode_jpeg(&encode_jpeg(&img, 70).unwrap(), &FrameLimits::default()).unwrap();
        let again = det.detect(&jpeg).unwrap();
        assert!(near(&again, found[0].centre), "{again:?} vs {:?}", found[0]);
    }
}
