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

use image::RgbImage;
use serde::{Deserialize, Serialize};

use miro_rl_core::config::{check_range, join, ConfigError, Validate};
use miro_rl_core::engagement::{validate_person_id, GUEST};

use crate::face::{DetectorConfig, Embedding, EncodeError, FaceBox, FaceDetect, FaceDetector, FaceEncoder, ModelInfo};
use crate::gallery::{Gallery, GalleryError};
use crate::track::{TrackConfig, Tracker, Vote};

/// MiRo-E's two eye cameras, named in the shared vocabulary.
pub use miro_rl_core::vocab::Camera;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EnrollConfig {
    /// Seconds between two samples of the face being enrolled.
    pub sample_interval: f64,
    /// Enrollment ends early once it has this many samples.
    pub max_samples: usize,
    /// Fewer samples than this at the end: refused.
    pub min_samples: usize,
    /// Longest enrollment a request may ask for, seconds.
    pub max_duration: f64,
}

impl Default for EnrollConfig {
    fn default() -> Self {
        EnrollConfig { sample_interval: 0.3, max_samples: 8, min_samples: 3, max_duration: 60.0 }
    }
}

impl Validate for EnrollConfig {
    fn validate(&self, p: &str) -> Result<(), ConfigError> {
        check_range(p, "sample_interval", self.sample_interval, 0.0, 60.0, false)?;
        check_range(p, "max_samples", self.max_samples as f64, 1.0, 1000.0, false)?;
        check_range(p, "min_samples", self.min_samples as f64, 1.0, self.max_samples as f64, false)?;
        check_range(p, "max_duration", self.max_duration, 0.0, 3600.0, true)?;
        Ok(())
    }
}

impl EnrollConfig {
    /// The duration an enroll request (`miro_rl_msgs/Enroll`'s `duration`) asks for, as
    /// [`Input::Enroll`] takes it: 0 asks for `default`; anything else is passed on as given, and
    /// the pipeline refuses it unless it is in (0, `max_duration`] (negative, NaN, infinite, too long).
    pub fn requested_duration(requested: f32, default: f64) -> f64 {
        if requested == 0.0 {
            default
        } else {
            f64::from(requested)
        }
    }

    /// How long a caller waits for the answer to an enroll request: the longest enrollment
    /// allowed plus `margin` seconds, whatever the request asked for (a config that passed
    /// [`Validate`] and a finite, non-negative margin give a finite wait).
    pub fn reply_timeout(&self, margin: f64) -> std::time::Duration {
        std::time::Duration::try_from_secs_f64(self.max_duration + margin)
            .unwrap_or(std::time::Duration::from_secs(3600))
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VisionConfig {
    pub detector: DetectorConfig,
    pub tracks: TrackConfig,
    pub enroll: EnrollConfig,
    /// Frames larger than this are refused (pixels).
    pub max_width: u32,
    pub max_height: u32,
}

impl Default for VisionConfig {
    fn default() -> Self {
        VisionConfig {
            detector: DetectorConfig::default(),
            tracks: TrackConfig::default(),
            enroll: EnrollConfig::default(),
            max_width: 1920,
            max_height: 1080,
        }
    }
}

impl Validate for VisionConfig {
    fn validate(&self, p: &str) -> Result<(), ConfigError> {
        self.detector.validate(&join(p, "detector"))?;
        self.tracks.validate(&join(p, "tracks"))?;
        self.enroll.validate(&join(p, "enroll"))?;
        check_range(p, "max_width", self.max_width as f64, 1.0, 16384.0, false)?;
        check_range(p, "max_height", self.max_height as f64, 1.0, 16384.0, false)?;
        Ok(())
    }
}

#[derive(Debug, Clone, PartialEq)]
pub enum Input {
    /// A decoded frame at full resolution; `stamp` is its header time (copied into the events).
    Frame {
        camera: Camera,
        stamp: f64,
        image: RgbImage,
    },
    /// Enroll the single face in view as `id` over `duration` seconds (added to any embeddings
    /// `id` already has: forget first to replace them).
    Enroll {
        id: String,
        duration: f64,
    },
    /// Cancel a running enrollment (nothing is added).
    CancelEnroll,
    /// Delete a person from the gallery.
    Forget {
        id: String,
    },
    Tick,
}

/// One face in one frame.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FaceReport {
    pub camera: Camera,
    pub bbox: FaceBox,
    /// The detector's score.
    pub score: f64,
    pub track: u64,
    /// The track's smoothed identity: the person, or `None` for a guest (or not yet recognised).
    pub id: Option<String>,
    /// False until the track has been recognised once.
    pub recognised: bool,
    /// True once the identity has enough agreeing votes.
    pub confirmed: bool,
    /// Mean distance of the votes for the identity (infinite before any).
    pub distance: f32,
    /// Confidence in the identity, in [0, 1].
    pub confidence: f32,
}

impl FaceReport {
    /// The person's id, or `_guest`.
    pub fn label(&self) -> &str {
        self.id.as_deref().unwrap_or(GUEST)
    }
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FrameRefusal {
    #[error("the frame is empty ({0}x{1})")]
    Empty(u32, u32),
    #[error("the frame is {0}x{1}, larger than the {2}x{3} allowed")]
    TooLarge(u32, u32, u32, u32),
    #[error("the frame stamp {0} is not finite")]
    BadStamp(f64),
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EnrollRefusal {
    #[error("{0}")]
    BadId(String),
    #[error("duration {0} s is outside (0, {1}]")]
    BadDuration(f64, f64),
    #[error("an enrollment of {0:?} is already running")]
    Busy(String),
    #[error("{count} faces in view of the {} camera: enrollment needs exactly one", camera.label())]
    SeveralFaces { camera: Camera, count: usize },
    #[error("no face was seen")]
    NoFace,
    #[error("only {got} samples of the face, {needed} needed")]
    TooFewSamples { got: usize, needed: usize },
    #[error("the samples disagree (distance {0:.3} between two of them): more than one person in view?")]
    Inconsistent(f32),
    #[error("this face is already enrolled as {0:?}")]
    AlreadyEnrolledAs(String),
    #[error("cancelled")]
    Cancelled,
    #[error("the gallery refused the samples: {0}")]
    Gallery(String),
}

#[derive(Debug, Clone, PartialEq)]
pub enum Event {
    /// Every frame: its faces (possibly none).
    Faces {
        camera: Camera,
        stamp: f64,
        width: u32,
        height: u32,
        faces: Vec<FaceReport>,
    },
    /// An enrolled person is in view (confirmed track), once per frame that shows them; or, as
    /// [`GUEST`], a confirmed face that matches no one (at most one guest per frame), with a
    /// confidence that grows with its distance past the threshold (at least 0.5).
    PersonSeen {
        camera: Camera,
        stamp: f64,
        id: String,
        confidence: f32,
        track: u64,
    },
    TrackLost {
        camera: Camera,
        track: u64,
        id: Option<String>,
    },
    EnrollStarted {
        id: String,
        until: f64,
    },
    EnrollProgress {
        id: String,
        samples: usize,
    },
    EnrollDone {
        id: String,
        samples: usize,
        total: usize,
    },
    EnrollRefused {
        id: String,
        reason: EnrollRefusal,
    },
    Forgotten {
        id: String,
        existed: bool,
    },
    /// The gallery changed (enroll or forget): save it.
    GalleryChanged,
    FrameRefused {
        camera: Camera,
        stamp: f64,
        reason: FrameRefusal,
    },
    EncodeFailed {
        camera: Camera,
        track: u64,
        error: EncodeError,
    },
}

#[derive(Debug, Clone)]
struct Enrollment {
    id: String,
    until: f64,
    samples: Vec<Embedding>,
    last_sample: Option<f64>,
}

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
    /// With rustface as the detector. `cfg` must have passed [`Validate`].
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
    pub fn deadline(&self) -> Option<f64> {
        let e = self.enrolling.as_ref().map(|e| e.until);
        match (self.tracker.deadline(), e) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        }
    }

    pub fn handle(&mut self, input: Input, now: f64, out: &mut Vec<Event>) {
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

    fn timeouts(&mut self, now: f64, out: &mut Vec<Event>) {
        for t in self.tracker.expire(now) {
            let id = t.identity(self.cfg.tracks.confirm_votes).and_then(|i| i.id);
            out.push(Event::TrackLost { camera: t.camera, track: t.id, id });
        }
        if self.enrolling.as_ref().is_some_and(|e| now >= e.until) {
            self.finish_enroll(out);
        }
    }

    fn start_enroll(&mut self, id: String, duration: f64, now: f64, out: &mut Vec<Event>) {
        let refusal = if let Err(e) = validate_person_id(&id) {
            Some(EnrollRefusal::BadId(e.to_string()))
        } else if !(duration.is_finite() && duration > 0.0 && duration <= self.cfg.enroll.max_duration) {
            Some(EnrollRefusal::BadDuration(duration, self.cfg.enroll.max_duration))
        } else {
            self.enrolling.as_ref().map(|e| EnrollRefusal::Busy(e.id.clone()))
        };
        match refusal {
            Some(reason) => out.push(Event::EnrollRefused { id, reason }),
            None => {
                let until = now + duration;
                self.enrolling = Some(Enrollment { id: id.clone(), until, samples: Vec::new(), last_sample: None });
                out.push(Event::EnrollStarted { id, until });
            }
        }
    }

    fn finish_enroll(&mut self, out: &mut Vec<Event>) {
        let Some(e) = self.enrolling.take() else { return };
        let id = e.id.clone();
        match self.check_samples(&e) {
            Err(reason) => out.push(Event::EnrollRefused { id, reason }),
            Ok(()) => {
                let samples = e.samples.len();
                match self.gallery.enroll(&e.id, e.samples) {
                    Ok(total) => {
                        self.tracker.clear_votes();
                        out.push(Event::EnrollDone { id, samples, total });
                        out.push(Event::GalleryChanged);
                    }
                    Err(err) => out.push(Event::EnrollRefused { id, reason: EnrollRefusal::Gallery(err.to_string()) }),
                }
            }
        }
    }

    fn check_samples(&self, e: &Enrollment) -> Result<(), EnrollRefusal> {
        let needed = self.cfg.enroll.min_samples;
        if e.samples.is_empty() {
            return Err(EnrollRefusal::NoFace);
        }
        if e.samples.len() < needed {
            return Err(EnrollRefusal::TooFewSamples { got: e.samples.len(), needed });
        }
        let worst = e
            .samples
            .iter()
            .flat_map(|a| e.samples.iter().map(move |b| a.distance(b, self.model.metric)))
            .fold(0.0f32, f32::max);
        if worst >= self.gallery.threshold {
            return Err(EnrollRefusal::Inconsistent(worst));
        }
        for s in &e.samples {
            if let Some(other) = self.gallery.identify(s).id {
                if other != e.id {
                    return Err(EnrollRefusal::AlreadyEnrolledAs(other));
                }
            }
        }
        Ok(())
    }

    fn frame(&mut self, camera: Camera, stamp: f64, image: &RgbImage, now: f64, out: &mut Vec<Event>) {
        let (w, h) = image.dimensions();
        let refusal = if !stamp.is_finite() {
            Some(FrameRefusal::BadStamp(stamp))
        } else if w == 0 || h == 0 {
            Some(FrameRefusal::Empty(w, h))
        } else if w > self.cfg.max_width || h > self.cfg.max_height {
            Some(FrameRefusal::TooLarge(w, h, self.cfg.max_width, self.cfg.max_height))
        } else {
            None
        };
        if let Some(reason) = refusal {
            out.push(Event::FrameRefused { camera, stamp, reason });
            return;
        }

        let detections: Vec<_> = self.detector.detect(image).into_iter().filter(|d| d.bbox.is_valid_in(w, h)).collect();
        let tracks = self.tracker.update(camera, &detections, now);
        let due = self.tracker.due_for_recognition(&tracks, now);

        // Enrollment: one sample of the single face in view, now and then.
        let mut enroll_sample: Option<(usize, Embedding)> = None;
        let mut enroll_refused = None;
        if let Some(e) = &self.enrolling {
            if detections.len() > 1 {
                enroll_refused = Some(EnrollRefusal::SeveralFaces { camera, count: detections.len() });
            } else if detections.len() == 1
                && e.samples.len() < self.cfg.enroll.max_samples
                && e.last_sample.map_or(true, |t| now - t >= self.cfg.enroll.sample_interval)
            {
                match self.encoder.encode(image, &detections[0].bbox) {
                    Ok(emb) if emb.dims() == self.model.dims && emb.is_finite() => enroll_sample = Some((0, emb)),
                    Ok(emb) => out.push(Event::EncodeFailed {
                        camera,
                        track: tracks[0],
                        error: if emb.is_finite() {
                            EncodeError::WrongSize { got: emb.dims(), expected: self.model.dims }
                        } else {
                            EncodeError::NotFinite
                        },
                    }),
                    Err(error) => out.push(Event::EncodeFailed { camera, track: tracks[0], error }),
                }
            }
        }
        if let Some(reason) = enroll_refused {
            let e = self.enrolling.take().expect("enrolling");
            out.push(Event::EnrollRefused { id: e.id, reason });
        }

        // Recognition of the tracks that are due (reusing the enrollment sample's embedding).
        for track in due {
            let Some(di) = tracks.iter().position(|&t| t == track) else { continue };
            let emb = match &enroll_sample {
                Some((i, emb)) if *i == di => Ok(emb.clone()),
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

        let mut faces = Vec::with_capacity(detections.len());
        let mut seen = Vec::new();
        let mut guest_seen = false;
        let threshold = self.gallery.threshold;
        for (d, &track) in detections.iter().zip(&tracks) {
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
        out.push(Event::Faces { camera, stamp, width: w, height: h, faces });
        out.extend(seen);

        if let Some((_, emb)) = enroll_sample {
            if let Some(e) = &mut self.enrolling {
                e.samples.push(emb);
                e.last_sample = Some(now);
                out.push(Event::EnrollProgress { id: e.id.clone(), samples: e.samples.len() });
                if e.samples.len() >= self.cfg.enroll.max_samples {
                    self.finish_enroll(out);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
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
        v.handle(Input::Frame { camera: Camera::Left, stamp: 100.0 + now, image: frame(faces) }, now, &mut out);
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
        assert_eq!(v.deadline(), Some(1.1));
        let mut out = Vec::new();
        v.handle(Input::Tick, 1.0, &mut out);
        assert!(out.is_empty());
        v.handle(Input::Tick, 1.1, &mut out);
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
        v.handle(Input::Enroll { id: "bob".into(), duration: 3.0 }, 0.0, &mut out);
        assert!(matches!(&out[..], [Event::EnrollStarted { until, .. }] if *until == 3.0));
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
        v.handle(Input::Enroll { id: "bob".into(), duration: 1.0 }, 0.0, &mut out);
        show(&mut v, &[], 0.5);
        assert_eq!(v.deadline(), Some(1.0));
        out.clear();
        v.handle(Input::Tick, 1.0, &mut out);
        assert_eq!(out, vec![Event::EnrollRefused { id: "bob".into(), reason: EnrollRefusal::NoFace }]);
        // Two faces.
        v.handle(Input::Enroll { id: "bob".into(), duration: 2.0 }, 2.0, &mut out);
        let ev = show(&mut v, &[(b(100.0, 100.0), GREEN), (b(400.0, 100.0), BLUE)], 2.1);
        assert!(ev
            .iter()
            .any(|e| matches!(e, Event::EnrollRefused { reason: EnrollRefusal::SeveralFaces { count: 2, .. }, .. })));
        assert!(!v.is_enrolling());
        // Alice's face under another name.
        v.handle(Input::Enroll { id: "carol".into(), duration: 5.0 }, 4.0, &mut out);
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
        v.handle(Input::Enroll { id: "_guest".into(), duration: 2.0 }, 20.0, &mut out);
        v.handle(Input::Enroll { id: "dave".into(), duration: f64::NAN }, 20.0, &mut out);
        v.handle(Input::Enroll { id: "dave".into(), duration: 2.0 }, 20.0, &mut out);
        v.handle(Input::Enroll { id: "erin".into(), duration: 2.0 }, 20.0, &mut out);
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
        v.handle(Input::Forget { id: "alice".into() }, 0.2, &mut out);
        assert_eq!(out, vec![Event::Forgotten { id: "alice".into(), existed: true }, Event::GalleryChanged]);
        let ev = show(&mut v, &[(b(100.0, 100.0), RED)], 0.3);
        assert_eq!(faces_of(&ev)[0].id, None);
        assert!(!persons_seen(&ev).contains(&"alice".to_string()));
        out.clear();
        v.handle(Input::Forget { id: "alice".into() }, 0.4, &mut out);
        assert_eq!(out, vec![Event::Forgotten { id: "alice".into(), existed: false }]);
    }

    #[test]
    fn bad_frames_are_refused() {
        let mut v = vision(gallery_with(&[]), VisionConfig::default());
        let mut out = Vec::new();
        v.handle(Input::Frame { camera: Camera::Right, stamp: 1.0, image: RgbImage::new(0, 0) }, 0.0, &mut out);
        v.handle(Input::Frame { camera: Camera::Right, stamp: 1.0, image: RgbImage::new(4000, 10) }, 0.0, &mut out);
        v.handle(Input::Frame { camera: Camera::Right, stamp: f64::NAN, image: RgbImage::new(64, 64) }, 0.0, &mut out);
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
