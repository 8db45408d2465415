//! Things placed in 3-D in front of a camera, turned into a [`Scene`] to render: a face photo at a
//! point (sized by the height in metres it spans) and balls of a known diameter. The mock robot
//! uses it with its own world geometry (`miro_e::view`), so what it draws is projected with the same
//! [`CameraModel`] that the vision node measures bearings, elevations and ranges with.

use image::RgbImage;

use crate::camera::CameraModel;
use crate::face::FaceDetector;
use crate::synth::{prepare_photo, Background, BallPlacement, FacePlacement, Scene};

/// A face photo ready to be placed in 3-D: cropped around its face (when the detector finds exactly
/// one) and sized so that the face spans `face_m` in the world, whatever the photo's framing (a
/// portrait, a half-length shot). The crop is centred on the face, `CROP` face heights tall.
#[derive(Debug, Clone)]
pub struct Portrait {
    pub photo: RgbImage,
    /// The height in the world the whole (cropped) photo spans, m.
    pub height_m: f64,
}

const CROP: f32 = 2.6;

impl Portrait {
    /// `fallback_m`: the height the whole photo spans when no single face is found in it.
    pub fn new(photo: &RgbImage, detector: &mut FaceDetector, face_m: f64, fallback_m: f64) -> Self {
        let faces = detector.detect_photo(photo);
        let (w, h) = photo.dimensions();
        let Some(face) = (faces.len() == 1).then(|| faces[0].bbox) else {
            return Portrait { photo: prepare_photo(photo, 400), height_m: fallback_m };
        };
        let side = (face.h * CROP).min(w as f32).min(h as f32);
        let (cx, cy) = face.centre();
        let x0 = (cx - side / 2.0).clamp(0.0, w as f32 - side) as u32;
        let y0 = (cy - side / 2.0).clamp(0.0, h as f32 - side) as u32;
        let crop = image::imageops::crop_imm(photo, x0, y0, side as u32, side as u32).to_image();
        let height_m = face_m * side as f64 / face.h as f64;
        Portrait { photo: prepare_photo(&crop, 400), height_m }
    }
}

/// A photo whose centre is at `at` (camera frame, `[forward, left, up]`, m) spanning `height_m`.
#[derive(Debug, Clone, Copy)]
pub struct PhotoAt<'a> {
    pub photo: &'a RgbImage,
    pub at: [f64; 3],
    pub height_m: f64,
}

/// A ball of `diameter_m` centred at `at` (camera frame, m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BallAt {
    pub at: [f64; 3],
    pub diameter_m: f64,
    pub colour: [u8; 3],
}

/// The scene `camera` sees: each photo and ball in front of it and at least partly inside the frame.
pub fn stage<'a>(camera: &CameraModel, background: Background, photos: &[PhotoAt<'a>], balls: &[BallAt]) -> Scene<'a> {
    let mut scene = Scene::new(camera.width, camera.height);
    scene.background = background;
    let margin = |centre: [f64; 2], half: f64| {
        centre[0] + half >= 0.0
            && centre[1] + half >= 0.0
            && centre[0] - half < camera.width as f64
            && centre[1] - half < camera.height as f64
    };
    for p in photos {
        if p.at[0] <= 0.05 {
            continue; // behind the camera or touching it
        }
        let Some(centre) = camera.project(p.at) else { continue };
        let height = camera.focal_px * p.height_m / p.at[0];
        if height >= 2.0 && margin(centre, height) {
            scene.faces.push(FacePlacement {
                photo: p.photo,
                centre: [centre[0] as f32, centre[1] as f32],
                height: height as f32,
            });
        }
    }
    for b in balls {
        if b.at[0] <= 0.0 {
            continue;
        }
        let Some((centre, radius)) = camera.project_ball(b.at, b.diameter_m) else { continue };
        if radius >= 1.0 && margin(centre, radius) {
            scene.balls.push(BallPlacement {
                centre: [centre[0] as f32, centre[1] as f32],
                radius: radius as f32,
                colour: b.colour,
            });
        }
    }
    scene
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ball::{BallConfig, BallDetector, BallPercept};
    use crate::camera::BALL_DIAMETER_M;
    use crate::synth::render;

    #[test]
    fn a_staged_ball_is_found_where_it_was_put() {
        let cam = CameraModel::miro_e(640, 360);
        let mut detector = BallDetector::new(BallConfig::default());
        for at in [[0.6, 0.1, -0.1], [0.8, -0.3, -0.2], [0.3, 0.1, 0.05]] {
            let scene = stage(
                &cam,
                Background::default(),
                &[],
                &[BallAt { at, diameter_m: BALL_DIAMETER_M, colour: BallPlacement::BLUE }],
            );
            assert_eq!(scene.balls.len(), 1, "{at:?}");
            let seen = detector
                .detect(&render(&scene))
                .unwrap_or_else(|| panic!("ball at {at:?} (radius {} px) not seen", scene.balls[0].radius));
            let percept = BallPercept::new(seen, &cam, BALL_DIAMETER_M).expect("percept");
            let (bearing, elevation) = crate::camera::direction_of(at);
            let range = (at[0] * at[0] + at[1] * at[1] + at[2] * at[2]).sqrt();
            assert!((percept.bearing - bearing).abs() < 0.02, "{at:?}: bearing {} vs {bearing}", percept.bearing);
            assert!((percept.elevation - elevation).abs() < 0.02, "{at:?}");
            assert!((percept.range - range).abs() < 0.1 * range, "{at:?}: range {} vs {range}", percept.range);
        }
    }

    #[test]
    fn a_photo_without_a_face_spans_the_fallback_height() {
        let photo = RgbImage::from_pixel(300, 200, image::Rgb([120, 110, 100]));
        let mut detector = FaceDetector::new(crate::face::DetectorConfig::default());
        let p = Portrait::new(&photo, &mut detector, 0.2, 0.55);
        assert_eq!(p.height_m, 0.55);
        assert_eq!(p.photo.dimensions(), (300, 200));
    }

    #[test]
    fn things_behind_or_outside_are_not_drawn() {
        let cam = CameraModel::miro_e(320, 176);
        let photo = RgbImage::new(10, 10);
        let photos = [
            PhotoAt { photo: &photo, at: [-1.0, 0.0, 0.0], height_m: 0.4 },
            PhotoAt { photo: &photo, at: [0.5, 5.0, 0.0], height_m: 0.4 },
            PhotoAt { photo: &photo, at: [0.5, 0.0, 0.0], height_m: 0.4 },
        ];
        let balls = [BallAt { at: [-0.5, 0.0, 0.0], diameter_m: 0.055, colour: BallPlacement::BLUE }];
        let scene = stage(&cam, Background::default(), &photos, &balls);
        assert_eq!(scene.faces.len(), 1);
        assert!((scene.faces[0].height - (cam.focal_px * 0.4 / 0.5) as f32).abs() < 1e-3);
        assert!(scene.balls.is_empty());
    }
}
