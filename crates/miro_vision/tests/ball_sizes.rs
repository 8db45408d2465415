//! The ball at every size the robot sees it (issue #17 item 2): a shaded blue ball with a highlight,
//! radius 8 to 120 px in a 640x360 frame, in the middle, off-centre and partly out of the frame, on
//! four textured rooms, through JPEG at quality 70. Renderings are `miro_vision::synth`'s.
//!
//! Where it fails (and so is not asked here): below 8 px. At 5 px the mask's edge, on half pixels,
//! lies off the circle by more than `max_fit_error` allows (5 of these 16 renderings are missed);
//! allowing it (a floor of 0.5 px RMS) lets blobs of a few pixels in the face photos through, at the
//! detection scale of a large photo (`tests/ball.rs`, `no_ball_in_face_photos`).

use image::RgbImage;
use miro_vision::ball::{BallConfig, BallDetector};
use miro_vision::frame::{decode_jpeg, encode_jpeg, FrameLimits};
use miro_vision::synth::{render, Background, BallPlacement, Scene};

fn through_jpeg(scene: &Scene, quality: u8) -> RgbImage {
    decode_jpeg(&encode_jpeg(&render(scene), quality).unwrap(), &FrameLimits::default()).unwrap()
}

/// Beige (the default), grey-blue, greenish and dark rooms.
fn room(seed: u64) -> Background {
    let rooms = [
        Background::default().corners,
        [[150, 160, 175], [120, 130, 150], [90, 95, 110], [140, 145, 160]],
        [[120, 140, 110], [160, 170, 140], [80, 90, 70], [110, 120, 100]],
        [[60, 55, 50], [90, 80, 70], [40, 38, 35], [70, 60, 50]],
    ];
    Background { seed, corners: rooms[(seed % 4) as usize], ..Background::default() }
}

#[test]
fn radius_8_to_120_px_at_640x360_inside_and_partly_out_of_the_frame() {
    let mut det = BallDetector::new(BallConfig::default());
    let mut n = 0;
    for r in [8.0f32, 12.0, 20.0, 55.0, 90.0, 120.0] {
        // Middle, off-centre, cut by the left edge (half out), cut by the bottom right corner.
        let places = [(320.3, 180.2), (200.7, 170.0), (r * 0.5, 180.0), (600.0, 360.0 - r * 0.4)];
        for (x, y) in places {
            for seed in 0..4u64 {
                let scene = Scene {
                    background: room(seed),
                    balls: vec![BallPlacement::blue([x, y], r)],
                    ..Scene::new(640, 360)
                };
                let what = format!("r={r} at ({x}, {y}) in room {seed}");
                let s = det.detect(&through_jpeg(&scene, 70)).unwrap_or_else(|| panic!("{what}: no ball"));
                let dc = (s.centre[0] - x).hypot(s.centre[1] - y);
                assert!((s.radius - r).abs() / r <= 0.1, "{what}: radius {}", s.radius);
                assert!(dc <= 0.1 * r + 2.0, "{what}: centre {:?}", s.centre);
                n += 1;
            }
        }
    }
    assert_eq!(n, 6 * 4 * 4);
}
