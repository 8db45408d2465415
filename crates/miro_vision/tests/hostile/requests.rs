//! Person ids and the `~enroll` / `~forget` requests (any id, any duration, at any moment of an
//! enrollment), with frames and ticks in between on a clock that now and then steps back.

use image::{Rgb, RgbImage};
use miro_rl_core::engagement::{validate_person_id, GUEST};
use miro_rl_core::time::{Clocked, RosTime, WallTime};
use miro_testkit::proptest_config;
use miro_vision::face::{Detection, DummyEncoder, Embedding, FaceBox, FaceEncoder, ScriptedDetector};
use miro_vision::gallery::Gallery;
use miro_vision::pipeline::{Camera, EnrollConfig, EnrollRefusal, Event, Input, Vision, VisionConfig};
use proptest::prelude::*;

use super::SEED;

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
    #![proptest_config(proptest_config(250, SEED))]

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
                    Input::Frame { camera: Camera::Left, stamp: RosTime::from_secs(*stamp), image: frame(*w, *h, faces) }
                }
                Request::Tick => Input::Tick,
            };
            v.handle(input, WallTime::from_secs(now), &mut out);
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
                prop_assert!(!d.secs().is_nan(), "deadline {}", d);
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

#[test]
fn detections_outside_the_frame_do_not_enroll() {
    // A detector's box outside the frame (or NaN) is dropped before it reaches the encoder.
    let g = Gallery::new(&DummyEncoder::default().model());
    let mut v = Vision::new(VisionConfig::default(), DummyEncoder::default(), ScriptedDetector::default(), g).unwrap();
    let mut out = Vec::new();
    v.handle(Input::Enroll { id: "erin".into(), duration: 1.0 }, WallTime::from_secs(0.0), &mut out);
    for k in 0..10 {
        let bad = [FaceBox::new(f32::NAN, 0.0, 10.0, 10.0), FaceBox::new(500.0, 0.0, 10.0, 10.0)];
        v.detector_mut().script.push_back(bad.iter().map(|&bbox| Detection { bbox, score: 10.0 }).collect());
        v.handle(
            Input::Frame { camera: Camera::Right, stamp: RosTime::from_secs(k as f64), image: RgbImage::new(64, 48) },
            WallTime::from_secs(k as f64 * 0.2),
            &mut out,
        );
    }
    v.handle(Input::Tick, WallTime::from_secs(2.5), &mut out);
    assert!(out.iter().any(|e| matches!(e, Event::EnrollRefused { reason: EnrollRefusal::NoFace, .. })), "{out:?}");
    assert!(v.gallery().persons.is_empty());
}

proptest! {
    #![proptest_config(proptest_config(500, SEED))]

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
        v.handle(Input::Enroll { id: "dave".into(), duration: d }, WallTime::from_secs(5.0), &mut out);
        let ok = d.is_finite() && d > 0.0 && d <= max_duration;
        prop_assert_eq!(v.is_enrolling(), ok, "{} s: {:?}", d, out);
        if !ok {
            let refused = matches!(&out[..], [Event::EnrollRefused { reason: EnrollRefusal::BadDuration(..), .. }]);
            prop_assert!(refused, "{:?}", out);
        } else {
            prop_assert!(v.deadline().is_some_and(|t| t.is_finite() && t.secs() <= 5.0 + max_duration));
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
        v.handle(Input::Enroll { id: "dave".into(), duration: d }, WallTime::from_secs(0.0), &mut out);
        assert!(
            matches!(&out[..], [Event::EnrollRefused { reason: EnrollRefusal::BadDuration(..), .. }]),
            "{requested}: {out:?}"
        );
    }
    assert_eq!(EnrollConfig::requested_duration(0.0, 3.0), 3.0);
}
