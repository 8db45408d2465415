//! [`Vision`]: the face side of MiRo-E's eyes as one sans-IO state machine, in the style of
//! `miro_rl_core::engagement`: `handle(input, now, &mut events)` and `deadline()`.
//!
//! Inputs are decoded frames (per camera, with their stamps), enrollment and forget requests, and
//! ticks. Per frame: detect faces, associate them with the camera's tracks, recognise the tracks
//! that are due (new and unconfirmed ones, confirmed ones only every `recheck_after`), and report
//! every face plus a `PersonSeen` for each confirmed enrolled person, and for the first confirmed
//! face of the frame that matches no one enrolled (as [`GUEST`]). Enrollment collects the
//! embeddings of the single face in view for the requested duration; it is refused when several
//! faces are in view, when no face was seen, when the samples disagree, or when the face is
//! already enrolled as someone else. The caller saves the gallery on `GalleryChanged`.
//!
//! **Clocks.** The pipeline's own timing (tracks lost after `lost_after`, recognition rechecks,
//! enrollment samples and durations) runs on the caller's monotonic clock, [`WallTime`]: it is
//! about how long a face has been in front of the camera in real seconds, whatever the stamps say
//! and however late a frame is processed. A frame's header stamp ([`RosTime`]) is only carried
//! through, into the events that report on that frame.
//!
//! Files: `config.rs` (the settings), `events.rs` (inputs, events, refusals), `enroll.rs`
//! (enrollment), this one (frames, tracks and recognition).

use image::RgbImage;

use miro_rl_core::engagement::GUEST;
use miro_rl_core::time::{Clocked, RosTime, WallTime};

use crate::face::{Detection, FaceDetect, FaceDetector, FaceEncoder, ModelInfo};
use crate::gallery::{Gallery, GalleryError};
use crate::track::{Tracker, Vote};

mod config;
mod enroll;
mod events;

pub use config::{EnrollConfig, VisionConfig};
pub use events::{EnrollRefusal, Event, FaceReport, FrameRefusal, Input};

use enroll::Enrollment;

/// MiRo-E's two eye cameras, named in the shared vocabulary.
pub use miro_rl_core::vocab::Camera;

/// Faces from frames, against a gallery. Generic over the encoder (and the detector, for tests).
pub struct Vision<E: FaceEncoder, D: FaceDetect = FaceDetector> {
    cfg: VisionConfig,
    encoder: E,
    detector: D,
    model: ModelInfo,
    gallery: Gallery,
    tracker: Tracker,
    enrolling: Option<Enrollment>,
}

impl<E: FaceEncoder> Vision<E, FaceDetector> {
    /// With rustface as the detector. `cfg` must have passed [`miro_rl_core::config::Validate`].
    pub fn with_rustface(cfg: VisionConfig, encoder: E, gallery: Gallery) -> Result<Self, GalleryError> {
        let detector = FaceDetector::new(cfg.detector.clone());
        Vision::new(cfg, encoder, detector, gallery)
    }
}

impl<E: FaceEncoder, D: FaceDetect> Vision<E, D> {
    /// The gallery must be valid and from the encoder's model.
    pub fn new(cfg: VisionConfig, encoder: E, detector: D, gallery: Gallery) -> Result<Self, GalleryError> {
        let model = encoder.model();
        gallery.validate()?;
        gallery.check_model(&model)?;
        let tracker = Tracker::new(cfg.tracks.clone());
        Ok(Vision { cfg, encoder, detector, model, gallery, tracker, enrolling: None })
    }

    pub fn config(&self) -> &VisionConfig {
        &self.cfg
    }

    pub fn gallery(&self) -> &Gallery {
        &self.gallery
    }

    pub fn tracker(&self) -> &Tracker {
        &self.tracker
    }

    pub fn encoder(&self) -> &E {
        &self.encoder
    }

    pub fn detector_mut(&mut self) -> &mut D {
        &mut self.detector
    }

    pub fn is_enrolling(&self) -> bool {
        self.enrolling.is_some()
    }

    /// The next time at which `Tick` has something to do (a track to lose, an enrollment to end).
    pub fn deadline(&self) -> Option<WallTime> {
        let e = self.enrolling.as_ref().map(|e| e.until);
        match (self.tracker.deadline(), e) {
            (Some(a), Some(b)) => Some(a.earliest(b)),
            (a, b) => a.or(b),
        }
    }

    /// Handles one input at `now` (the caller's monotonic clock); the events go to `out`.
    pub fn handle(&mut self, input: Input, now: WallTime, out: &mut Vec<Event>) {
        self.timeouts(now, out);
        match input {
            Input::Frame { camera, stamp, image } => self.frame(camera, stamp, &image, now, out),
            Input::Enroll { id, duration } => self.start_enroll(id, duration, now, out),
            Input::CancelEnroll => {
                if let Some(e) = self.enrolling.take() {
                    out.push(Event::EnrollRefused { id: e.id, reason: EnrollRefusal::Cancelled });
                }
            }
            Input::Forget { id } => {
                let existed = self.gallery.forget(&id);
                out.push(Event::Forgotten { id, existed });
                if existed {
                    self.tracker.clear_votes();
                    out.push(Event::GalleryChanged);
                }
            }
            Input::Tick => {}
        }
    }

    fn timeouts(&mut self, now: WallTime, out: &mut Vec<Event>) {
        for t in self.tracker.expire(now) {
            let id = t.identity(self.cfg.tracks.confirm_votes).and_then(|i| i.id);
            out.push(Event::TrackLost { camera: t.camera, track: t.id, id });
        }
        if self.enrolling.as_ref().is_some_and(|e| now >= e.until) {
            self.finish_enroll(out);
        }
    }

    fn refusal(&self, stamp: RosTime, w: u32, h: u32) -> Option<FrameRefusal> {
        if !stamp.is_finite() {
            Some(FrameRefusal::BadStamp(stamp))
        } else if w == 0 || h == 0 {
            Some(FrameRefusal::Empty(w, h))
        } else if w > self.cfg.max_width || h > self.cfg.max_height {
            Some(FrameRefusal::TooLarge(w, h, self.cfg.max_width, self.cfg.max_height))
        } else {
            None
        }
    }

    fn frame(&mut self, camera: Camera, stamp: RosTime, image: &RgbImage, now: WallTime, out: &mut Vec<Event>) {
        let (w, h) = image.dimensions();
        if let Some(reason) = self.refusal(stamp, w, h) {
            out.push(Event::FrameRefused { camera, stamp, reason });
            return;
        }

        let detections: Vec<_> = self.detector.detect(image).into_iter().filter(|d| d.bbox.is_valid_in(w, h)).collect();
        let tracks = self.tracker.update(camera, &detections, now);
        let due = self.tracker.due_for_recognition(&tracks, now);
        let enroll_sample = self.enroll_sample(camera, image, &detections, &tracks, now, out);

        // Recognition of the tracks that are due (reusing the enrollment sample's embedding).
        for track in due {
            let Some(di) = tracks.iter().position(|&t| t == track) else { continue };
            let emb = match &enroll_sample {
                Some(emb) if di == 0 => Ok(emb.clone()),
                _ => self.encoder.encode(image, &detections[di].bbox),
            };
            match emb {
                Ok(emb) => {
                    let m = self.gallery.identify(&emb);
                    self.tracker.vote(track, Vote::from(&m), now);
                }
                Err(error) => {
                    self.tracker.attempted(track, now);
                    out.push(Event::EncodeFailed { camera, track, error });
                }
            }
        }

        let (faces, seen) = self.reports(camera, stamp, &detections, &tracks);
        out.push(Event::Faces { camera, stamp, width: w, height: h, faces });
        out.extend(seen);
        if let Some(emb) = enroll_sample {
            self.add_sample(emb, now, out);
        }
    }

    /// Every face of the frame, and who is seen: each confirmed enrolled person, and at most one
    /// guest (the first confirmed face that matches no one).
    fn reports(
        &self,
        camera: Camera,
        stamp: RosTime,
        detections: &[Detection],
        tracks: &[u64],
    ) -> (Vec<FaceReport>, Vec<Event>) {
        let mut faces = Vec::with_capacity(detections.len());
        let mut seen = Vec::new();
        let mut guest_seen = false;
        let threshold = self.gallery.threshold;
        for (d, &track) in detections.iter().zip(tracks) {
            let ident = self.tracker.identity(track);
            let report = FaceReport {
                camera,
                bbox: d.bbox,
                score: d.score,
                track,
                id: ident.as_ref().and_then(|i| i.id.clone()),
                recognised: ident.is_some(),
                confirmed: ident.as_ref().is_some_and(|i| i.confirmed),
                distance: ident.as_ref().map_or(f32::INFINITY, |i| i.distance),
                confidence: ident.as_ref().map_or(0.0, |i| i.confidence),
            };
            match (&report.id, report.confirmed) {
                (Some(id), true) => {
                    seen.push(Event::PersonSeen { camera, stamp, id: id.clone(), confidence: report.confidence, track })
                }
                (None, true) if report.recognised && !guest_seen => {
                    guest_seen = true;
                    let confidence = (1.0 - threshold / report.distance.max(threshold)).clamp(0.0, 1.0).max(0.5);
                    seen.push(Event::PersonSeen { camera, stamp, id: GUEST.into(), confidence, track });
                }
                _ => {}
            }
            faces.push(report);
        }
        (faces, seen)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::face::{Embedding, FaceBox};
    use crate::track::TrackConfig;
    use miro_rl_core::config::Validate;

    fn w(t: f64) -> WallTime {
        WallTime::from_secs(t)
    }
    use crate::face::{DummyEncoder, ScriptedDetector};
    use image::Rgb;

    const RED: Rgb<u8> = Rgb([220, 30, 30]);
    const GREEN: Rgb<u8> = Rgb([30, 200, 40]);
    const BLUE: Rgb<u8> = Rgb([20, 40, 230]);

    fn b(x: f32, y: f32) -> FaceBox {
        FaceBox::new(x, y, 60.0, 60.0)
    }

    /// A grey 640x360 frame with a square "face" of each colour at its box.
    fn frame(faces: &[(FaceBox, Rgb<u8>)]) -> RgbImage {
        let mut img = RgbImage::from_pixel(640, 360, Rgb([100, 100, 100]));
        for (fb, c) in faces {
            for y in fb.y as u32..(fb.y + fb.h) as u32 {
                for x in fb.x as u32..(fb.x + fb.w) as u32 {
                    img.put_pixel(x, y, *c);
                }
            }
        }
        img
    }

    fn vision(gallery: Gallery, cfg: VisionConfig) -> Vision<DummyEncoder, ScriptedDetector> {
        Vision::new(cfg, DummyEncoder::default(), ScriptedDetector::default(), gallery).unwrap()
    }

    fn gallery_with(persons: &[(&str, Rgb<u8>)]) -> Gallery {
        let mut g = Gallery::new(&DummyEncoder::default().model());
        for (id, c) in persons {
            let e = Embedding(c.0.iter().map(|v| *v as f32 / 255.0).collect());
            g.enroll(id, vec![e]).unwrap();
        }
        g
    }

    /// Shows `faces` on the left camera at `now`; returns the events.
    fn show(v: &mut Vision<DummyEncoder, ScriptedDetector>, faces: &[(FaceBox, Rgb<u8>)], now: f64) -> Vec<Event> {
        let boxes: Vec<FaceBox> = faces.iter().map(|f| f.0).collect();
        v.detector_mut().set(&boxes);
        let mut out = Vec::new();
        v.handle(
            Input::Frame { camera: Camera::Left, stamp: RosTime::from_secs(100.0 + now), image: frame(faces) },
            w(now),
            &mut out,
        );
        out
    }

    fn faces_of(events: &[Event]) -> Vec<FaceReport> {
        events
            .iter()
            .find_map(|e| match e {
                Event::Faces { faces, .. } => Some(faces.clone()),
                _ => None,
            })
            .expect("a Faces event")
    }

    fn persons_seen(events: &[Event]) -> Vec<String> {
        events
            .iter()
            .filter_map(|e| match e {
                Event::PersonSeen { id, .. } => Some(id.clone()),
                _ => None,
            })
            .collect()
    }

    #[test]
    fn a_track_is_recognised_until_confirmed_then_only_rechecked() {
        let cfg = VisionConfig::default(); // confirm_votes 2, recheck_after 3 s
        let mut v = vision(gallery_with(&[("alice", RED)]), cfg);
        let mut seen_at = Vec::new();
        for k in 0..60 {
            let t = k as f64 / 15.0; // 4 s at 15 fps
            let ev = show(&mut v, &[(b(100.0 + k as f32, 100.0), RED)], t);
            let f = faces_of(&ev);
            assert_eq!(f.len(), 1);
            assert_eq!(f[0].id.as_deref(), Some("alice"));
            if !persons_seen(&ev).is_empty() {
                seen_at.push(k);
            }
            if k == 40 {
                // Two recognitions (to confirm), none more within recheck_after.
                assert_eq!(v.encoder().calls, 2);
            }
        }
        // Person seen from the 2nd frame on; one recheck after 3 s.
        assert_eq!(seen_at, (1..60).collect::<Vec<_>>());
        assert_eq!(v.encoder().calls, 3);
    }

    #[test]
    fn an_unknown_face_is_a_guest_not_the_nearest_person() {
        let mut v = vision(gallery_with(&[("alice", RED), ("bob", GREEN)]), VisionConfig::default());
        for k in 0..5 {
            let ev = show(&mut v, &[(b(300.0, 100.0), BLUE)], k as f64 * 0.1);
            let f = faces_of(&ev);
            assert_eq!(f[0].id, None);
            assert_eq!(f[0].label(), "_guest");
            assert!(f[0].recognised);
            // The guest engages once the track is confirmed (the 2nd vote), never as alice or bob.
            let want: Vec<String> = if f[0].confirmed { vec![GUEST.into()] } else { vec![] };
            assert_eq!(persons_seen(&ev), want, "frame {k}");
            assert_eq!(f[0].confirmed, k >= 1, "frame {k}");
        }
        // Two unknown faces in one frame: one guest.
        let ev = show(&mut v, &[(b(300.0, 100.0), BLUE), (b(100.0, 100.0), BLUE)], 0.6);
        assert!(persons_seen(&ev).len() <= 1);
    }

    #[test]
    fn identity_is_smoothed_over_the_track() {
        let cfg = VisionConfig {
            tracks: TrackConfig { confirm_votes: 2, max_votes: 5, recheck_after: 0.0, ..Default::default() },
            ..Default::default()
        };
        let mut v = vision(gallery_with(&[("alice", RED)]), cfg);
        for k in 0..4 {
            show(&mut v, &[(b(100.0, 100.0), RED)], k as f64 * 0.1);
        }
        // One odd frame (the face looks like no one): still alice.
        let ev = show(&mut v, &[(b(100.0, 100.0), BLUE)], 0.4);
        assert_eq!(faces_of(&ev)[0].id.as_deref(), Some("alice"));
        assert_eq!(persons_seen(&ev), vec!["alice"]);
        // Consistently someone else: the identity follows.
        let mut last = Vec::new();
        for k in 5..12 {
            last = show(&mut v, &[(b(100.0, 100.0), BLUE)], k as f64 * 0.1);
        }
        assert_eq!(faces_of(&last)[0].id, None);
        assert!(!persons_seen(&last).contains(&"alice".to_string()));
    }

    #[test]
    fn tracks_are_lost_and_reported() {
        let mut v = vision(gallery_with(&[("alice", RED)]), VisionConfig::default());
        show(&mut v, &[(b(100.0, 100.0), RED)], 0.0);
        show(&mut v, &[(b(100.0, 100.0), RED)], 0.1);
        assert_eq!(v.deadline(), Some(w(1.1)));
        let mut out = Vec::new();
        v.handle(Input::Tick, w(1.0), &mut out);
        assert!(out.is_empty());
        v.handle(Input::Tick, w(1.1), &mut out);
        assert!(matches!(&out[..], [Event::TrackLost { id: Some(a), .. }] if a == "alice"), "{out:?}");
        assert!(v.tracker().tracks().is_empty());
        // Back in view: a new track, recognised again.
        let calls = v.encoder().calls;
        show(&mut v, &[(b(100.0, 100.0), RED)], 2.0);
        assert_eq!(v.encoder().calls, calls + 1);
    }

    #[test]
    fn enrollment_collects_the_single_face_then_recognises_it() {
        let mut v = vision(gallery_with(&[("alice", RED)]), VisionConfig::default());
        let mut out = Vec::new();
        v.handle(Input::Enroll { id: "bob".into(), duration: 3.0 }, w(0.0), &mut out);
        assert!(matches!(&out[..], [Event::EnrollStarted { until, .. }] if *until == w(3.0)));
        let mut all = Vec::new();
        for k in 0..40 {
            all.extend(show(&mut v, &[(b(200.0, 100.0), GREEN)], 0.05 + k as f64 / 15.0));
            if !v.is_enrolling() {
                break;
            }
        }
        let done: Vec<_> = all.iter().filter(|e| matches!(e, Event::EnrollDone { .. })).collect();
        assert!(matches!(done[..], [Event::EnrollDone { id, samples: 8, total: 8 }] if id == "bob"), "{done:?}");
        assert!(all.contains(&Event::GalleryChanged));
        assert!(v.gallery().contains("bob"));
        // Identities are recomputed after the change: bob is now recognised.
        let ev = show(&mut v, &[(b(200.0, 100.0), GREEN)], 3.0);
        let ev2 = show(&mut v, &[(b(200.0, 100.0), GREEN)], 3.1);
        assert_eq!(faces_of(&ev)[0].id.as_deref(), Some("bob"));
        assert_eq!(persons_seen(&ev2), vec!["bob"]);
    }

    #[test]
    fn enrollment_refuses_no_face_several_faces_and_known_faces() {
        let mut v = vision(gallery_with(&[("alice", RED)]), VisionConfig::default());
        let mut out = Vec::new();
        // No face during the whole duration.
        v.handle(Input::Enroll { id: "bob".into(), duration: 1.0 }, w(0.0), &mut out);
        show(&mut v, &[], 0.5);
        assert_eq!(v.deadline(), Some(w(1.0)));
        out.clear();
        v.handle(Input::Tick, w(1.0), &mut out);
        assert_eq!(out, vec![Event::EnrollRefused { id: "bob".into(), reason: EnrollRefusal::NoFace }]);
        // Two faces.
        v.handle(Input::Enroll { id: "bob".into(), duration: 2.0 }, w(2.0), &mut out);
        let ev = show(&mut v, &[(b(100.0, 100.0), GREEN), (b(400.0, 100.0), BLUE)], 2.1);
        assert!(ev
            .iter()
            .any(|e| matches!(e, Event::EnrollRefused { reason: EnrollRefusal::SeveralFaces { count: 2, .. }, .. })));
        assert!(!v.is_enrolling());
        // Alice's face under another name.
        v.handle(Input::Enroll { id: "carol".into(), duration: 5.0 }, w(4.0), &mut out);
        let mut all = Vec::new();
        for k in 0..20 {
            all.extend(show(&mut v, &[(b(100.0, 100.0), RED)], 4.1 + k as f64 * 0.35));
        }
        assert!(
            all.iter().any(|e| matches!(e,
            Event::EnrollRefused { reason: EnrollRefusal::AlreadyEnrolledAs(a), .. } if a == "alice")),
            "{all:?}"
        );
        assert!(!all.contains(&Event::GalleryChanged));
        assert!(!v.gallery().contains("bob") && !v.gallery().contains("carol"));
        // Bad requests.
        out.clear();
        v.handle(Input::Enroll { id: "_guest".into(), duration: 2.0 }, w(20.0), &mut out);
        v.handle(Input::Enroll { id: "dave".into(), duration: f64::NAN }, w(20.0), &mut out);
        v.handle(Input::Enroll { id: "dave".into(), duration: 2.0 }, w(20.0), &mut out);
        v.handle(Input::Enroll { id: "erin".into(), duration: 2.0 }, w(20.0), &mut out);
        out.retain(|e| !matches!(e, Event::TrackLost { .. }));
        assert!(matches!(&out[0], Event::EnrollRefused { reason: EnrollRefusal::BadId(_), .. }));
        assert!(matches!(&out[1], Event::EnrollRefused { reason: EnrollRefusal::BadDuration(..), .. }));
        assert!(matches!(&out[2], Event::EnrollStarted { .. }));
        assert!(matches!(&out[3], Event::EnrollRefused { reason: EnrollRefusal::Busy(_), .. }));
    }

    #[test]
    fn forget_removes_a_person_who_then_is_a_guest() {
        let mut v = vision(gallery_with(&[("alice", RED)]), VisionConfig::default());
        show(&mut v, &[(b(100.0, 100.0), RED)], 0.0);
        show(&mut v, &[(b(100.0, 100.0), RED)], 0.1);
        let mut out = Vec::new();
        v.handle(Input::Forget { id: "alice".into() }, w(0.2), &mut out);
        assert_eq!(out, vec![Event::Forgotten { id: "alice".into(), existed: true }, Event::GalleryChanged]);
        let ev = show(&mut v, &[(b(100.0, 100.0), RED)], 0.3);
        assert_eq!(faces_of(&ev)[0].id, None);
        assert!(!persons_seen(&ev).contains(&"alice".to_string()));
        out.clear();
        v.handle(Input::Forget { id: "alice".into() }, w(0.4), &mut out);
        assert_eq!(out, vec![Event::Forgotten { id: "alice".into(), existed: false }]);
    }

    #[test]
    fn bad_frames_are_refused() {
        let mut v = vision(gallery_with(&[]), VisionConfig::default());
        let mut out = Vec::new();
        v.handle(
            Input::Frame { camera: Camera::Right, stamp: RosTime::from_secs(1.0), image: RgbImage::new(0, 0) },
            w(0.0),
            &mut out,
        );
        v.handle(
            Input::Frame { camera: Camera::Right, stamp: RosTime::from_secs(1.0), image: RgbImage::new(4000, 10) },
            w(0.0),
            &mut out,
        );
        v.handle(
            Input::Frame { camera: Camera::Right, stamp: RosTime::from_secs(f64::NAN), image: RgbImage::new(64, 64) },
            w(0.0),
            &mut out,
        );
        assert!(matches!(out[0], Event::FrameRefused { reason: FrameRefusal::Empty(0, 0), .. }));
        assert!(matches!(out[1], Event::FrameRefused { reason: FrameRefusal::TooLarge(..), .. }));
        assert!(matches!(out[2], Event::FrameRefused { reason: FrameRefusal::BadStamp(_), .. }));
        assert_eq!(v.detector_mut().calls, 0);
    }

    #[test]
    fn a_gallery_of_another_model_is_refused() {
        let other = ModelInfo { name: "other".into(), ..DummyEncoder::default().model() };
        let r = Vision::new(
            VisionConfig::default(),
            DummyEncoder::default(),
            ScriptedDetector::default(),
            Gallery::new(&other),
        );
        assert!(matches!(r, Err(GalleryError::Model { .. })));
    }

    #[test]
    fn config_validates_with_key_paths() {
        assert!(VisionConfig::default().validate("vision").is_ok());
        let mut c = VisionConfig::default();
        c.enroll.min_samples = 20;
        assert_eq!(c.validate("vision").unwrap_err().key, "vision.enroll.min_samples");
        let text = "tracks:\n  lost_after: 2.0\n";
        let c: VisionConfig = miro_rl_core::config::from_yaml(text, "vision").unwrap();
        assert_eq!(c.tracks.lost_after, 2.0);
        assert!(miro_rl_core::config::from_yaml::<VisionConfig>("colour: 1\n", "vision").is_err());
    }
}
