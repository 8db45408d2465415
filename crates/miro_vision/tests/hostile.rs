//! Hostile input, by machine: gallery files (a valid gallery with one thing changed, cut short,
//! bit-flipped, or garbage), person ids and the `~enroll` / `~forget` requests (any id, any
//! duration, at any moment of an enrollment), photos of any bytes, images of any size through
//! the ball detector and the box reduction, and `CompressedImage.format` strings. (The JPEG frame
//! decoder's own proptest is in `src/frame.rs`.)
//!
//! Whatever arrives: no panic; a gallery either loads whole (the persons and embeddings it was
//! saved with, bit for bit) or is refused with a reason; a refused request changes nothing; only
//! a valid id is ever enrolled; the gallery changes only with a `GalleryChanged` event.
//!
//! Budget: fixed case counts per test and a fixed seed (see `config()`), no failure files.

use image::{Rgb, RgbImage};
use miro_rl_core::engagement::{validate_person_id, GUEST};
use miro_vision::ball::{BallConfig, BallDetector};
use miro_vision::face::{decode_photo, Detection, DummyEncoder, Embedding, FaceBox, FaceEncoder, ScriptedDetector};
use miro_vision::frame::{box_downscale, check_format, encode_jpeg};
use miro_vision::gallery::Gallery;
use miro_vision::pipeline::{Camera, EnrollConfig, EnrollRefusal, Event, Input, Vision, VisionConfig};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use serde_yaml::Value;

/// A fixed seed, so CI runs the same cases every time; `PROPTEST_RNG_SEED` / `PROPTEST_CASES`
/// override it for a longer hunt. No failure persistence: a found case becomes a named test.
fn config(cases: u32) -> Config {
    let mut c = Config { cases, failure_persistence: None, ..Config::default() };
    if std::env::var_os("PROPTEST_RNG_SEED").is_none() {
        c.rng_seed = RngSeed::Fixed(0x6d69_726f_5f72_6c04);
    }
    if let Some(n) = std::env::var("PROPTEST_CASES").ok().and_then(|s| s.parse().ok()) {
        c.cases = n;
    }
    c
}

fn gallery() -> Gallery {
    let mut g = Gallery::new(&DummyEncoder::default().model());
    g.enroll("alice", vec![Embedding(vec![0.9, 0.1, 0.1]), Embedding(vec![0.85, 0.12, 0.1])]).unwrap();
    g.enroll("bob", vec![Embedding(vec![0.1, 0.9, 0.1])]).unwrap();
    g.enroll("carol-2.b_x", vec![Embedding(vec![0.1, 0.1, 1e-7])]).unwrap();
    g
}

/// Every node below the root, with its path (keys as strings, sequence indices as numbers).
fn nodes(v: &Value, path: &mut Vec<Value>, out: &mut Vec<Vec<Value>>) {
    let children: Vec<(Value, &Value)> = match v {
        Value::Mapping(m) => m.iter().map(|(k, c)| (k.clone(), c)).collect(),
        Value::Sequence(s) => s.iter().enumerate().map(|(i, c)| (Value::from(i), c)).collect(),
        _ => return,
    };
    for (k, c) in children {
        path.push(k);
        out.push(path.clone());
        nodes(c, path, out);
        path.pop();
    }
}

fn at<'a>(v: &'a mut Value, path: &[Value]) -> &'a mut Value {
    path.iter().fold(v, |v, k| match k {
        Value::Number(n) => v.get_mut(n.as_u64().unwrap() as usize).unwrap(),
        k => v.get_mut(k).unwrap(),
    })
}

#[derive(Debug, Clone)]
enum Damage {
    Replace(prop::sample::Index, Value),
    Remove(prop::sample::Index),
    /// A person's key renamed (to any string).
    RenamePerson(prop::sample::Index, String),
    Truncate(prop::sample::Index),
    FlipBit(prop::sample::Index, u8),
    DuplicateLine(prop::sample::Index),
    DeleteLine(prop::sample::Index),
}

fn value() -> impl Strategy<Value = Value> {
    prop_oneof![
        Just(Value::from(f64::NAN)),
        Just(Value::from(f64::INFINITY)),
        Just(Value::from(1e39)),
        Just(Value::from(-1.0)),
        Just(Value::from(0)),
        Just(Value::from(u64::MAX)),
        Just(Value::Null),
        Just(Value::from("miro_rl/gallery")),
        "\\PC{0,6}".prop_map(Value::from),
        Just(Value::Sequence(vec![])),
        Just(Value::Sequence(vec![Value::from(0.5); 4])),
        Just(Value::Mapping(Default::default())),
    ]
}

fn damage() -> impl Strategy<Value = Damage> {
    let idx = any::<prop::sample::Index>;
    prop_oneof![
        4 => (idx(), value()).prop_map(|(i, v)| Damage::Replace(i, v)),
        2 => idx().prop_map(Damage::Remove),
        2 => (idx(), prop_oneof!["[a-z]{1,5}", "\\PC{0,8}", Just(GUEST.to_string()), Just(String::new())]).prop_map(|(i, s)| Damage::RenamePerson(i, s)),
        1 => idx().prop_map(Damage::Truncate),
        2 => (idx(), 0u8..8).prop_map(|(i, b)| Damage::FlipBit(i, b)),
        1 => idx().prop_map(Damage::DuplicateLine),
        1 => idx().prop_map(Damage::DeleteLine),
    ]
}

/// The damaged file's bytes.
fn damaged(g: &Gallery, d: &Damage) -> Vec<u8> {
    let text = g.to_yaml();
    let mut doc: Value = serde_yaml::from_str(&text).unwrap();
    let mut all = Vec::new();
    nodes(&doc, &mut Vec::new(), &mut all);
    let lines: Vec<&str> = text.lines().collect();
    match d {
        Damage::Replace(i, v) => {
            let path: &Vec<Value> = i.get(&all);
            *at(&mut doc, path) = v.clone();
            serde_yaml::to_string(&doc).unwrap().into_bytes()
        }
        Damage::Remove(i) => {
            let path: &Vec<Value> = i.get(&all);
            let (last, parent) = path.split_last().unwrap();
            match at(&mut doc, parent) {
                Value::Mapping(m) => {
                    m.remove(last);
                }
                Value::Sequence(s) => {
                    s.remove(last.as_u64().unwrap() as usize);
                }
                _ => unreachable!(),
            }
            serde_yaml::to_string(&doc).unwrap().into_bytes()
        }
        Damage::RenamePerson(i, name) => {
            let persons = doc.get_mut("persons").unwrap().as_mapping_mut().unwrap();
            let keys: Vec<Value> = persons.keys().cloned().collect();
            let k = i.get(&keys).clone();
            let v = persons.remove(&k).unwrap();
            persons.insert(Value::from(name.as_str()), v);
            serde_yaml::to_string(&doc).unwrap().into_bytes()
        }
        Damage::Truncate(i) => text.as_bytes()[..i.index(text.len() + 1)].to_vec(),
        Damage::FlipBit(i, b) => {
            let mut bytes = text.into_bytes();
            let j = i.index(bytes.len());
            bytes[j] ^= 1 << b;
            bytes
        }
        Damage::DuplicateLine(i) | Damage::DeleteLine(i) => {
            let mut ls: Vec<&str> = lines.clone();
            let j = i.index(ls.len());
            if matches!(d, Damage::DuplicateLine(_)) {
                ls.insert(j, lines[j]);
            } else {
                ls.remove(j);
            }
            (ls.join("\n") + "\n").into_bytes()
        }
    }
}

proptest! {
    #![proptest_config(config(1500))]

    #[test]
    fn a_damaged_gallery_loads_whole_or_not_at_all(d in damage()) {
        let good = gallery();
        let bytes = damaged(&good, &d);
        let Ok(text) = std::str::from_utf8(&bytes) else { return Ok(()) };
        match Gallery::from_yaml(text) {
            Ok(g) => {
                // Whatever changed, no person and no embedding did (the checksum), and what
                // loaded is valid and saves to itself.
                prop_assert_eq!(&g.persons, &good.persons, "{:?} gave other persons:\n{}", d, text);
                prop_assert!(g.validate().is_ok());
                let again = Gallery::from_yaml(&g.to_yaml());
                prop_assert_eq!(again.as_ref(), Ok(&g));
            }
            Err(e) => prop_assert!(!e.to_string().is_empty()),
        }
    }

    #[test]
    fn garbage_is_never_a_gallery(text in "\\PC{0,400}") {
        prop_assert!(Gallery::from_yaml(&text).is_err());
    }
}

/// Ids for requests: valid, near-valid, unicode, control characters, path tricks.
fn any_id() -> impl Strategy<Value = String> {
    prop_oneof![
        3 => prop_oneof![Just("alice".to_string()), Just("bob".to_string()), Just("dave".to_string())],
        2 => "[a-zA-Z0-9][a-zA-Z0-9._-]{0,10}",
        1 => "[a-z]{1,5}[ /\\\\\u{0}\u{7}\u{e9}\u{202e}\n][a-z]{0,3}",
        1 => "[a-z]{65,70}",
        1 => prop_oneof![Just(GUEST.to_string()), Just(String::new()), Just("../x".into()), Just(".hidden".into())],
        1 => "\\PC{0,10}",
    ]
}

#[derive(Debug, Clone)]
enum Request {
    Enroll(String, f64),
    Cancel,
    Forget(String),
    /// A frame of this size with these face boxes (each painted a colour index) and stamp.
    Frame(u32, u32, Vec<(FaceBox, u8)>, f64),
    Tick,
}

fn duration() -> impl Strategy<Value = f64> {
    prop_oneof![
        3 => 0.1..3.0f64,
        1 => prop_oneof![Just(0.0), Just(-1.0), Just(60.0), Just(60.001), Just(f64::NAN), Just(f64::INFINITY), Just(f64::NEG_INFINITY), Just(f64::from(f32::MAX)), Just(1e-300)],
    ]
}

fn face_box() -> impl Strategy<Value = FaceBox> {
    prop_oneof![
        4 => (0.0..100.0f32, 0.0..60.0f32, 4.0..40.0f32).prop_map(|(x, y, s)| FaceBox::new(x, y, s, s)),
        1 => (any::<f32>(), any::<f32>(), any::<f32>(), any::<f32>()).prop_map(|(x, y, w, h)| FaceBox::new(x, y, w, h)),
    ]
}

fn request() -> impl Strategy<Value = Request> {
    prop_oneof![
        2 => (any_id(), duration()).prop_map(|(id, d)| Request::Enroll(id, d)),
        1 => Just(Request::Cancel),
        1 => any_id().prop_map(Request::Forget),
        6 => (
            prop_oneof![8 => Just((128u32, 72u32)), 1 => (0u32..200, 0u32..120)],
            prop::collection::vec((face_box(), 0u8..4), 0..3),
            prop_oneof![9 => 0.0..1e9f64, 1 => prop_oneof![Just(f64::NAN), Just(f64::INFINITY)]],
        )
            .prop_map(|((w, h), faces, stamp)| Request::Frame(w, h, faces, stamp)),
        1 => Just(Request::Tick),
    ]
}

const COLOURS: [[u8; 3]; 4] = [[230, 25, 25], [25, 230, 25], [25, 25, 230], [200, 200, 200]];

fn frame(w: u32, h: u32, faces: &[(FaceBox, u8)]) -> RgbImage {
    let mut img = RgbImage::from_pixel(w, h, Rgb([90, 90, 90]));
    for (b, c) in faces {
        if !b.is_valid_in(w, h) {
            continue;
        }
        let (x0, y0) = (b.x.max(0.0) as u32, b.y.max(0.0) as u32);
        let (x1, y1) = (((b.x + b.w) as u32).min(w), ((b.y + b.h) as u32).min(h));
        for y in y0..y1 {
            for x in x0..x1 {
                img.put_pixel(x, y, Rgb(COLOURS[*c as usize]));
            }
        }
    }
    img
}

proptest! {
    #![proptest_config(config(250))]

    #[test]
    fn enroll_and_forget_requests_of_any_kind(
        seq in prop::collection::vec((0.0..0.4f64, request()), 1..80),
        backwards in prop::collection::vec(any::<prop::sample::Index>(), 0..3),
    ) {
        let mut good = Gallery::new(&DummyEncoder::default().model());
        good.enroll("alice", vec![Embedding(vec![230.0 / 255.0, 25.0 / 255.0, 25.0 / 255.0])]).unwrap();
        let mut v = Vision::new(VisionConfig::default(), DummyEncoder::default(), ScriptedDetector::default(), good).unwrap();
        let jumps: Vec<usize> = backwards.iter().map(|i| i.index(seq.len())).collect();
        let mut now = 0.0;
        let mut out = Vec::new();
        for (k, (dt, req)) in seq.into_iter().enumerate() {
            // Mostly forward; now and then the clock steps back.
            now += if jumps.contains(&k) { -dt * 10.0 } else { dt };
            let before = v.gallery().clone();
            let was_enrolling = v.is_enrolling();
            let start = out.len();
            let input = match &req {
                Request::Enroll(id, d) => Input::Enroll { id: id.clone(), duration: *d },
                Request::Cancel => Input::CancelEnroll,
                Request::Forget(id) => Input::Forget { id: id.clone() },
                Request::Frame(w, h, faces, stamp) => {
                    v.detector_mut().set(&faces.iter().map(|(b, _)| *b).collect::<Vec<_>>());
                    Input::Frame { camera: Camera::Left, stamp: *stamp, image: frame(*w, *h, faces) }
                }
                Request::Tick => Input::Tick,
            };
            v.handle(input, now, &mut out);
            let new = &out[start..];
            let changed = new.iter().any(|e| matches!(e, Event::GalleryChanged));
            if !changed {
                prop_assert_eq!(v.gallery(), &before, "the gallery changed without GalleryChanged: {:?}", new);
            }
            prop_assert!(v.gallery().validate().is_ok());
            for id in v.gallery().persons.keys() {
                prop_assert!(validate_person_id(id).is_ok(), "{:?} is enrolled", id);
            }
            if let Some(d) = v.deadline() {
                prop_assert!(!d.is_nan(), "deadline {}", d);
            }
            match &req {
                Request::Enroll(id, d) => {
                    let bad_id = validate_person_id(id).is_err();
                    let bad_duration = !(d.is_finite() && *d > 0.0 && *d <= 60.0);
                    let refusal = new.iter().find_map(|e| match e {
                        Event::EnrollRefused { id: rid, reason } if rid == id => Some(reason.clone()),
                        _ => None,
                    });
                    let started = new.iter().any(|e| matches!(e, Event::EnrollStarted { .. }));
                    if bad_id {
                        prop_assert!(matches!(refusal, Some(EnrollRefusal::BadId(_))), "{:?}: {:?}", id, new);
                    } else if bad_duration {
                        prop_assert!(matches!(refusal, Some(EnrollRefusal::BadDuration(..))), "{}: {:?}", d, new);
                    } else if was_enrolling && !started {
                        prop_assert!(matches!(refusal, Some(EnrollRefusal::Busy(_))) || !v.is_enrolling(), "{:?}", new);
                    }
                    if bad_id || bad_duration {
                        prop_assert!(!started, "{:?} for {}s started: {:?}", id, d, new);
                        prop_assert_eq!(v.gallery(), &before);
                        let ended = new.iter().any(|e| {
                            matches!(
                                e,
                                Event::EnrollDone { .. }
                                    | Event::EnrollRefused {
                                        reason: EnrollRefusal::NoFace
                                            | EnrollRefusal::TooFewSamples { .. }
                                            | EnrollRefusal::Inconsistent(_)
                                            | EnrollRefusal::AlreadyEnrolledAs(_)
                                            | EnrollRefusal::Gallery(_),
                                        ..
                                    }
                            )
                        });
                        prop_assert_eq!(v.is_enrolling(), was_enrolling && !ended, "{:?}", new);
                    }
                    if started {
                        prop_assert!(v.is_enrolling());
                    }
                }
                Request::Forget(id) => {
                    let existed = before.contains(id);
                    let told = new.iter().any(|e| matches!(e, Event::Forgotten { id: f, existed: x } if f == id && *x == existed));
                    prop_assert!(told, "{:?}", new);
                    prop_assert_eq!(changed, existed);
                    prop_assert!(!v.gallery().contains(id));
                }
                Request::Frame(_, _, _, stamp) if !stamp.is_finite() => {
                    prop_assert!(new.iter().any(|e| matches!(e, Event::FrameRefused { .. })), "{:?}", new);
                }
                _ => {}
            }
            for e in new {
                if let Event::Faces { faces, .. } = e {
                    for f in faces {
                        prop_assert!(f.confidence.is_finite() && (0.0..=1.0).contains(&f.confidence), "{:?}", f);
                    }
                }
            }
        }
    }
}

proptest! {
    #![proptest_config(config(400))]

    #[test]
    fn photos_of_any_bytes(
        bytes in prop::collection::vec(any::<u8>(), 0..600),
        flips in prop::collection::vec((any::<prop::sample::Index>(), 0u8..8), 0..6),
        cut in any::<prop::sample::Index>(),
        png in any::<bool>(),
    ) {
        // Garbage, garbage behind a PNG or JPEG signature, and a real small photo damaged.
        let _ = decode_photo(&bytes);
        for magic in [&b"\x89PNG\r\n\x1a\n"[..], &[0xFF, 0xD8][..]] {
            let mut b = magic.to_vec();
            b.extend_from_slice(&bytes);
            prop_assert!(decode_photo(&b).is_err() || !bytes.is_empty());
        }
        let img = RgbImage::from_fn(24, 16, |x, y| Rgb([(x * 10) as u8, (y * 15) as u8, 128]));
        let mut photo = if png {
            let mut b = Vec::new();
            img.write_to(&mut std::io::Cursor::new(&mut b), image::ImageFormat::Png).unwrap();
            b
        } else {
            encode_jpeg(&img, 90).unwrap()
        };
        for (i, bit) in &flips {
            let j = i.index(photo.len());
            photo[j] ^= 1 << bit;
        }
        if let Ok(p) = decode_photo(&photo) {
            prop_assert!(p.width() <= 8192 && p.height() <= 8192);
        }
        let n = cut.index(photo.len());
        let _ = decode_photo(&photo[..n]);
    }

    #[test]
    fn format_strings(f in prop_oneof!["\\PC{0,30}", "[a-z0-9]{0,5}; ?(jpe?g|png) compressed ?[a-z0-9]{0,5}"]) {
        if check_format(&f).is_ok() {
            let l = f.to_ascii_lowercase();
            prop_assert!(l.contains("jpeg") || l.contains("jpg"), "{:?} accepted", f);
        } else {
            prop_assert!(!check_format(&f).unwrap_err().to_string().is_empty());
        }
    }

    #[test]
    fn images_of_any_size_through_the_ball_detector(
        w in prop_oneof![0u32..8, 0u32..700, Just(641), Just(1280)],
        h in prop_oneof![0u32..8, 0u32..100],
        scale in 0u32..10,
        seed in any::<u32>(),
        blob in prop::option::of((0u32..100, 0u32..100, 1u32..40)),
    ) {
        let mut x = seed | 1;
        let mut img = RgbImage::from_fn(w, h, |_, _| {
            x ^= x << 13;
            x ^= x >> 17;
            x ^= x << 5;
            Rgb([x as u8, (x >> 8) as u8, (x >> 16) as u8])
        });
        if let Some((cx, cy, r)) = blob {
            for (px, py, p) in img.enumerate_pixels_mut() {
                if (px as i64 - cx as i64).pow(2) + (py as i64 - cy as i64).pow(2) <= (r * r) as i64 {
                    *p = Rgb([20, 60, 220]);
                }
            }
        }
        let small = box_downscale(&img, scale);
        if w > 0 && h > 0 {
            let s = scale.max(1);
            prop_assert_eq!(small.dimensions(), ((w / s).max(1), (h / s).max(1)));
        }
        let mut d = BallDetector::new(BallConfig::default());
        if let Some(s) = d.detect(&img) {
            prop_assert!(s.centre.iter().all(|c| c.is_finite()) && s.radius.is_finite() && s.radius > 0.0, "{:?}", s);
            prop_assert!((0.0..=1.0).contains(&s.score) && (0.0..=1.0).contains(&s.visible), "{:?}", s);
        }
    }
}

#[test]
fn an_empty_image_reduces_without_panicking_regression() {
    // Found by images_of_any_size_through_the_ball_detector: box_downscale divided by zero on an
    // image with no rows or no columns, and the ball detector reduces any frame wider than its
    // max_width that way.
    for (w, h) in [(0, 0), (0, 5), (700, 0), (1280, 0)] {
        let img = RgbImage::new(w, h);
        let _ = box_downscale(&img, 2);
        assert_eq!(BallDetector::new(BallConfig::default()).detect(&img), None);
    }
}

#[test]
fn detections_outside_the_frame_do_not_enroll() {
    // A detector's box outside the frame (or NaN) is dropped before it reaches the encoder.
    let g = Gallery::new(&DummyEncoder::default().model());
    let mut v = Vision::new(VisionConfig::default(), DummyEncoder::default(), ScriptedDetector::default(), g).unwrap();
    let mut out = Vec::new();
    v.handle(Input::Enroll { id: "erin".into(), duration: 1.0 }, 0.0, &mut out);
    for k in 0..10 {
        let bad = [FaceBox::new(f32::NAN, 0.0, 10.0, 10.0), FaceBox::new(500.0, 0.0, 10.0, 10.0)];
        v.detector_mut().script.push_back(bad.iter().map(|&bbox| Detection { bbox, score: 10.0 }).collect());
        v.handle(
            Input::Frame { camera: Camera::Right, stamp: k as f64, image: RgbImage::new(64, 48) },
            k as f64 * 0.2,
            &mut out,
        );
    }
    v.handle(Input::Tick, 2.5, &mut out);
    assert!(out.iter().any(|e| matches!(e, Event::EnrollRefused { reason: EnrollRefusal::NoFace, .. })), "{out:?}");
    assert!(v.gallery().persons.is_empty());
}

proptest! {
    #![proptest_config(config(500))]

    #[test]
    fn enroll_request_durations_of_any_value(
        requested in prop_oneof![
            4 => any::<f32>(),
            1 => prop_oneof![Just(0.0f32), Just(-0.0), Just(f32::NAN), Just(f32::INFINITY), Just(f32::NEG_INFINITY), Just(f32::MAX), Just(f32::MIN_POSITIVE), 0.0..120.0f32],
        ],
        default in 0.1..60.0f64,
        max_duration in 0.5..3600.0f64,
    ) {
        // What the vision node does with an `~enroll` request's duration: no value makes the wait
        // for the answer unbounded (or panic), and only a duration within (0, max] starts.
        let cfg = VisionConfig { enroll: EnrollConfig { max_duration, ..EnrollConfig::default() }, ..VisionConfig::default() };
        let d = EnrollConfig::requested_duration(requested, default);
        if requested == 0.0 {
            prop_assert_eq!(d, default);
        } else {
            prop_assert!(d.to_bits() == f64::from(requested).to_bits());
        }
        let wait = cfg.enroll.reply_timeout(30.0);
        prop_assert!((max_duration..=max_duration + 30.0 + 1e-6).contains(&wait.as_secs_f64()));
        let g = Gallery::new(&DummyEncoder::default().model());
        let mut v = Vision::new(cfg, DummyEncoder::default(), ScriptedDetector::default(), g).unwrap();
        let mut out = Vec::new();
        v.handle(Input::Enroll { id: "dave".into(), duration: d }, 5.0, &mut out);
        let ok = d.is_finite() && d > 0.0 && d <= max_duration;
        prop_assert_eq!(v.is_enrolling(), ok, "{} s: {:?}", d, out);
        if !ok {
            let refused = matches!(&out[..], [Event::EnrollRefused { reason: EnrollRefusal::BadDuration(..), .. }]);
            prop_assert!(refused, "{:?}", out);
        } else {
            prop_assert!(v.deadline().is_some_and(|t| t.is_finite() && t <= 5.0 + max_duration));
        }
    }
}

#[test]
fn an_enroll_request_for_forever_is_refused_not_a_crash_regression() {
    // Found reading the vision node's `~enroll` service while writing the request property: it
    // waited `Duration::from_secs_f64(duration + 30.0)` for the answer, and an infinite (or
    // f32::MAX) duration made that panic, which exits the node (its panic hook); a negative or
    // NaN duration was silently taken as the default.
    assert!(std::panic::catch_unwind(|| std::time::Duration::from_secs_f64(f64::from(f32::INFINITY) + 30.0)).is_err());
    let cfg = EnrollConfig::default();
    assert_eq!(cfg.reply_timeout(30.0), std::time::Duration::from_secs(90));
    for requested in [f32::INFINITY, f32::MAX, f32::NAN, -1.0] {
        let d = EnrollConfig::requested_duration(requested, 3.0);
        let g = Gallery::new(&DummyEncoder::default().model());
        let mut v =
            Vision::new(VisionConfig::default(), DummyEncoder::default(), ScriptedDetector::default(), g).unwrap();
        let mut out = Vec::new();
        v.handle(Input::Enroll { id: "dave".into(), duration: d }, 0.0, &mut out);
        assert!(
            matches!(&out[..], [Event::EnrollRefused { reason: EnrollRefusal::BadDuration(..), .. }]),
            "{requested}: {out:?}"
        );
    }
    assert_eq!(EnrollConfig::requested_duration(0.0, 3.0), 3.0);
}
