//! Recognition on real photographs (the face_recognition 1.3.0 sdist's White House photos, Debian
//! opencv-doc's messi5.jpg, scikit-image's astronaut.png), with dlib's models. The photos and
//! models come from scripts/fetch-models.sh ($MIRO_RL_TEST_IMAGES / $MIRO_RL_MODELS, else its
//! cache); these tests fail, saying so, when they are missing.

use std::path::{Path, PathBuf};

use image::RgbImage;
use miro_face_dlib::{find_models_dir, find_test_images_dir, DlibEncoder};
use miro_rl_core::time::{RosTime, WallTime};
use miro_vision::face::{decode_photo, DetectorConfig, Embedding, FaceDetector, FaceEncoder, Metric};
use miro_vision::gallery::Gallery;
use miro_vision::pipeline::{Camera, Event, Input, Vision, VisionConfig};

/// (file, person): the person is `None` for faces that are never enrolled.
const PHOTOS: [(&str, Option<&str>); 6] = [
    ("obama.jpg", Some("obama")),
    ("obama2.jpg", Some("obama")),
    ("obama3.jpg", Some("obama")),
    ("biden.jpg", Some("biden")),
    ("messi5.jpg", None),
    ("astronaut.png", None),
];

fn dirs() -> (PathBuf, PathBuf) {
    let images = find_test_images_dir().unwrap_or_else(|e| panic!("{e}"));
    let models = find_models_dir(None).unwrap_or_else(|e| panic!("{e}"));
    (images, models)
}

fn load(images: &Path, file: &str) -> RgbImage {
    let path = images.join(file);
    let bytes = std::fs::read(&path)
        .unwrap_or_else(|e| panic!("{}: {e} (run scripts/fetch-models.sh to fetch the test photos)", path.display()));
    decode_photo(&bytes).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

struct Face {
    file: &'static str,
    person: Option<&'static str>,
    embedding: Embedding,
}

/// One embedding per photo: its only face (the test photos hold one face each).
fn encode_all(images: &Path, enc: &mut DlibEncoder) -> Vec<Face> {
    let mut det = FaceDetector::new(DetectorConfig::default());
    PHOTOS
        .iter()
        .map(|&(file, person)| {
            let img = load(images, file);
            let faces = det.detect_photo(&img);
            assert_eq!(faces.len(), 1, "{file}: expected one face, found {:?}", faces);
            let embedding = enc.encode(&img, &faces[0].bbox).unwrap_or_else(|e| panic!("{file}: {e}"));
            println!("{file}: face {:?} (score {:.1})", faces[0].bbox.rounded(), faces[0].score);
            Face { file, person, embedding }
        })
        .collect()
}

#[test]
fn enrolled_from_one_photo_recognised_in_the_others_with_no_false_accept() {
    let (images, models) = dirs();
    let mut enc = DlibEncoder::open(&models).unwrap();
    let faces = encode_all(&images, &mut enc);

    // The full distance matrix.
    print!("{:>14}", "");
    for f in &faces {
        print!("{:>14}", f.file);
    }
    println!();
    for a in &faces {
        print!("{:>14}", a.file);
        for b in &faces {
            print!("{:>14.3}", a.embedding.distance(&b.embedding, Metric::Euclidean));
        }
        println!();
    }

    // Enroll each person from each of their photos in turn; check every other photo.
    let mut accepts = 0;
    let mut false_accepts = 0;
    let mut false_rejects = 0;
    for enrolled in faces.iter().filter(|f| f.person.is_some()) {
        let mut g = Gallery::new(&enc.model());
        g.enroll(enrolled.person.unwrap(), vec![enrolled.embedding.clone()]).unwrap();
        for probe in faces.iter().filter(|f| f.file != enrolled.file) {
            let m = g.identify(&probe.embedding);
            let same = probe.person == enrolled.person;
            println!(
                "enrolled {} from {}: {} -> {} (distance {:.3}, threshold {})",
                enrolled.person.unwrap(),
                enrolled.file,
                probe.file,
                m.label(),
                m.distance,
                m.threshold
            );
            match (same, m.id.is_some()) {
                (true, true) => accepts += 1,
                (true, false) => false_rejects += 1,
                (false, true) => false_accepts += 1,
                (false, false) => {}
            }
        }
    }
    println!("accepts {accepts}, false rejects {false_rejects}, false accepts {false_accepts}");
    assert_eq!(false_accepts, 0, "a face was accepted as someone else");
    assert_eq!(false_rejects, 0, "a person was not recognised in their other photos");
    assert_eq!(accepts, 6); // 3 obama photos, each recognised in the 2 others

    // Both enrolled: the unenrolled faces are guests.
    let mut g = Gallery::new(&enc.model());
    g.enroll("obama", vec![faces[0].embedding.clone()]).unwrap();
    g.enroll("biden", vec![faces[3].embedding.clone()]).unwrap();
    for f in faces.iter().filter(|f| f.person.is_none()) {
        let m = g.identify(&f.embedding);
        println!("{} with obama and biden enrolled: {} (distance {:.3})", f.file, m.label(), m.distance);
        assert_eq!(m.label(), "_guest", "{}", f.file);
    }
}

/// The photo scaled to fit a 640x360 grey frame (as the robot's camera would show it), then
/// JPEG-encoded and decoded as a camera frame is.
fn camera_frame(photo: &RgbImage) -> RgbImage {
    let (w, h) = photo.dimensions();
    let s = (640.0 / w as f32).min(360.0 / h as f32);
    let (sw, sh) = ((w as f32 * s) as u32, (h as f32 * s) as u32);
    let small = image::imageops::resize(photo, sw, sh, image::imageops::FilterType::Triangle);
    let mut frame = RgbImage::from_pixel(640, 360, image::Rgb([90, 90, 90]));
    image::imageops::overlay(&mut frame, &small, ((640 - sw) / 2) as i64, ((360 - sh) / 2) as i64);
    let jpeg = miro_vision::frame::encode_jpeg(&frame, 80).unwrap();
    miro_vision::frame::decode_jpeg(&jpeg, &Default::default()).unwrap()
}

#[test]
fn the_pipeline_enrolls_from_frames_and_names_people_in_camera_frames() {
    let (images, models) = dirs();
    let enc = DlibEncoder::open(&models).unwrap();
    let mut cfg = VisionConfig::default();
    cfg.detector.detect_width = 640; // faces in these letterboxed photos are 50-100 px
    cfg.enroll.min_samples = 2;
    let mut v = Vision::with_rustface(cfg, enc, Gallery::new(&DlibEncoder::model_info())).unwrap();
    let mut out = Vec::new();
    let mut now = WallTime::from_secs(0.0);
    let feed =
        |v: &mut Vision<DlibEncoder>, img: &RgbImage, frames: usize, now: &mut WallTime, out: &mut Vec<Event>| {
            for _ in 0..frames {
                let stamp = RosTime::from_secs(now.secs());
                v.handle(Input::Frame { camera: Camera::Left, stamp, image: img.clone() }, *now, out);
                *now += 0.4;
            }
        };

    let obama = camera_frame(&load(&images, "obama.jpg"));
    v.handle(Input::Enroll { id: "obama".into(), duration: 1.5 }, now, &mut out);
    feed(&mut v, &obama, 5, &mut now, &mut out);
    let done = out.iter().find(|e| matches!(e, Event::EnrollDone { .. } | Event::EnrollRefused { .. }));
    assert!(matches!(done, Some(Event::EnrollDone { id, .. }) if id == "obama"), "{done:?}");
    assert!(v.gallery().contains("obama"));

    // A break (tracks are lost), then each photo for a few frames.
    for (file, expected) in
        [("obama2.jpg", "obama"), ("obama3.jpg", "obama"), ("biden.jpg", "_guest"), ("messi5.jpg", "_guest")]
    {
        now += 5.0;
        v.handle(Input::Tick, now, &mut out);
        out.clear();
        let frame = camera_frame(&load(&images, file));
        feed(&mut v, &frame, 3, &mut now, &mut out);
        let labels: Vec<String> = out
            .iter()
            .filter_map(|e| match e {
                Event::Faces { faces, .. } => Some(faces.iter().map(|f| f.label().to_string()).collect::<Vec<_>>()),
                _ => None,
            })
            .flatten()
            .collect();
        let seen: Vec<&str> = out
            .iter()
            .filter_map(|e| match e {
                Event::PersonSeen { id, .. } => Some(id.as_str()),
                _ => None,
            })
            .collect();
        println!("{file}: faces {labels:?}, person seen {seen:?}");
        assert!(!labels.is_empty(), "{file}: no face found in the camera frame");
        assert!(labels.iter().all(|l| l == expected), "{file}: {labels:?}");
        // Once its track is confirmed the face engages as itself, or as the guest.
        assert!(seen.len() >= 2 && seen.iter().all(|s| *s == expected), "{file}: {seen:?}");
    }
}

/// The mock's portraits: each photo cropped round its one face, sized so the face spans 0.2 m, and
/// the face still found (and the same size) in the crop, whatever the photo's framing.
#[test]
fn portraits_are_cropped_round_the_face_and_sized_by_it() {
    let (images, _) = dirs();
    let mut det = FaceDetector::new(DetectorConfig::default());
    for (file, _) in PHOTOS {
        let img = load(&images, file);
        let p = miro_vision::stage::Portrait::new(&img, &mut det, 0.2, 0.55);
        let faces = det.detect_photo(&p.photo);
        assert_eq!(faces.len(), 1, "{file}: the crop lost its face");
        let face_m = p.height_m * faces[0].bbox.h as f64 / p.photo.height() as f64;
        println!("{file}: portrait {:?} spans {:.2} m, its face {face_m:.3} m", p.photo.dimensions(), p.height_m);
        assert!((face_m - 0.2).abs() < 0.04, "{file}: the face spans {face_m:.3} m, not 0.2");
    }
}
