//! What the vision node's worker does that needs no ROS, so that it is tested here: the frame
//! queue ([`FrameQueue`]: the newest frame of each camera wins, at most `max_rate` a second per
//! camera), the counts its status reports ([`FrameStats`], [`Counting`]), and what an enroll or
//! forget request is answered and what the log says, from the pipeline's events ([`answer`],
//! [`log_line`]), and one frame looked at from its bytes to its ball, faces and debug picture
//! ([`look`]).

use miro_rl_core::engagement::GUEST;
use miro_rl_core::time::{RosTime, WallTime};

use crate::annotate::annotate;
use crate::ball::{BallConfig, BallDetector, BallPercept};
use crate::camera::CameraModel;
use crate::face::{Embedding, EncodeError, FaceBox, FaceDetect, FaceDetector, FaceEncoder, ModelInfo};
use crate::frame::{check_format, decode_jpeg, encode_jpeg, FrameError, FrameLimits};
use crate::pipeline::{Camera, EnrollRefusal, Event, Input, Vision};

/// A compressed camera frame as it arrived (a `sensor_msgs/CompressedImage`'s fields).
#[derive(Debug, Clone, PartialEq)]
pub struct RawFrame {
    pub stamp: RosTime,
    pub format: String,
    pub data: Vec<u8>,
}

/// What one frame showed, besides the pipeline's events.
#[derive(Debug, Clone, PartialEq)]
pub struct Looked {
    /// The camera at the frame's size.
    pub model: CameraModel,
    pub ball: Option<BallPercept>,
    /// The frame with the faces and the ball drawn, as JPEG (only when asked for).
    pub debug: Option<Vec<u8>>,
}

/// Decodes one frame (refused as [`FrameError`] when it is not a sound JPEG within `limits`),
/// finds the ball in it, and hands it to the face pipeline at `now` (its events go to `out`);
/// with `debug`, draws what was found on a copy and encodes it.
#[allow(clippy::too_many_arguments)]
pub fn look<E: FaceEncoder, D: FaceDetect>(
    vision: &mut Vision<E, D>,
    ball: &mut BallDetector,
    limits: &FrameLimits,
    camera: Camera,
    frame: &RawFrame,
    now: WallTime,
    debug: bool,
    out: &mut Vec<Event>,
) -> Result<Looked, FrameError> {
    check_format(&frame.format)?;
    let image = decode_jpeg(&frame.data, limits)?;
    let model = CameraModel::miro_e(image.width(), image.height());
    let percept = ball.detect(&image).and_then(|s| BallPercept::new(s, &model, ball.config().diameter_m));
    let keep = debug.then(|| image.clone());
    let first = out.len();
    vision.handle(Input::Frame { camera, stamp: frame.stamp, image }, now, out);
    let debug = keep.and_then(|mut image| {
        let faces: Vec<_> = out[first..]
            .iter()
            .filter_map(|e| match e {
                Event::Faces { faces, .. } => Some(faces.iter().cloned()),
                _ => None,
            })
            .flatten()
            .collect();
        annotate(&mut image, &faces, percept.as_ref().map(|b| &b.sighting));
        encode_jpeg(&image, 75).ok()
    });
    Ok(Looked { model, ball: percept, debug })
}

/// What the vision node's worker owns, without ROS: the face pipeline, the ball detector, the frame
/// queue, the counts for its status and the enroll request being served (its reply handle `R`).
pub struct Eyes<E: FaceEncoder, R, D: FaceDetect = FaceDetector> {
    pub vision: Vision<Counting<E>, D>,
    pub ball: BallDetector,
    pub limits: FrameLimits,
    pub queue: FrameQueue<RawFrame>,
    pub stats: FrameStats,
    pub enrolling: Pending<R>,
}

impl<E: FaceEncoder, R, D: FaceDetect> Eyes<E, R, D> {
    /// Frames at most `max_rate` a second per camera, as large as the pipeline's config allows.
    pub fn new(vision: Vision<Counting<E>, D>, ball: BallConfig, max_rate: f64) -> Self {
        let cfg = vision.config();
        let limits = FrameLimits { max_width: cfg.max_width, max_height: cfg.max_height, ..FrameLimits::default() };
        Eyes {
            vision,
            ball: BallDetector::new(ball),
            limits,
            queue: FrameQueue::new(max_rate),
            stats: FrameStats::default(),
            enrolling: Pending::default(),
        }
    }

    /// How long the worker may wait for a job at `now`: until the pipeline's deadline, the next
    /// frame due, or `other`, whichever is first, and at most `max` s.
    pub fn wait(&self, now: WallTime, other: WallTime, max: f64) -> f64 {
        let due = [self.vision.deadline(), self.queue.next_due(), Some(other)].into_iter().flatten();
        due.map(|t| t - now).fold(max, f64::min).max(0.0)
    }

    /// [`look`] at one frame.
    pub fn look(
        &mut self,
        camera: Camera,
        frame: &RawFrame,
        now: WallTime,
        debug: bool,
        out: &mut Vec<Event>,
    ) -> Result<Looked, FrameError> {
        look(&mut self.vision, &mut self.ball, &self.limits, camera, frame, now, debug, out)
    }
}

/// Frames waiting to be processed: one slot per camera, so a frame that arrives before its
/// camera's previous one was taken replaces it (older frames are skipped, and the node keeps up
/// at any frame rate); a camera's frame is taken at most once every `1 / max_rate` s.
#[derive(Debug)]
pub struct FrameQueue<T> {
    min_interval: f64,
    slots: [Slot<T>; 2],
}

#[derive(Debug)]
struct Slot<T> {
    waiting: Option<T>,
    last_taken: Option<WallTime>,
    arrived: u64,
    skipped: u64,
}

impl<T> Default for Slot<T> {
    fn default() -> Self {
        Slot { waiting: None, last_taken: None, arrived: 0, skipped: 0 }
    }
}

fn slot(camera: Camera) -> usize {
    match camera {
        Camera::Left => 0,
        Camera::Right => 1,
    }
}

impl<T> FrameQueue<T> {
    /// At most `max_rate` frames a second per camera (a positive rate, as `Params` validates).
    pub fn new(max_rate: f64) -> Self {
        FrameQueue { min_interval: 1.0 / max_rate, slots: Default::default() }
    }

    /// A frame arrived: it replaces any frame of its camera still waiting.
    pub fn push(&mut self, camera: Camera, frame: T) {
        let s = &mut self.slots[slot(camera)];
        s.arrived += 1;
        if s.waiting.replace(frame).is_some() {
            s.skipped += 1;
        }
    }

    /// The camera's waiting frame, if there is one and its camera is due at `now`.
    pub fn take(&mut self, camera: Camera, now: WallTime) -> Option<T> {
        let interval = self.min_interval;
        let s = &mut self.slots[slot(camera)];
        if s.last_taken.is_some_and(|t| now - t < interval) {
            return None;
        }
        let frame = s.waiting.take()?;
        s.last_taken = Some(now);
        Some(frame)
    }

    /// When the earliest waiting frame may be taken (`None`: nothing waits).
    pub fn next_due(&self) -> Option<WallTime> {
        let due = self.slots.iter().filter(|s| s.waiting.is_some()).map(|s| match s.last_taken {
            Some(t) => t + self.min_interval,
            None => WallTime::from_secs(f64::NEG_INFINITY),
        });
        due.min_by(|a, b| a.secs().total_cmp(&b.secs()))
    }

    /// Frames that arrived, of both cameras.
    pub fn arrived(&self) -> u64 {
        self.slots.iter().map(|s| s.arrived).sum()
    }

    /// Frames replaced by a newer one before they were taken, of both cameras.
    pub fn skipped(&self) -> u64 {
        self.slots.iter().map(|s| s.skipped).sum()
    }
}

/// What the node's status counts of the frames it processed.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FrameStats {
    /// Frames decoded and handed to the pipeline.
    pub processed: u64,
    /// The latest refused frame's reason (empty: none yet).
    pub last_refusal: String,
    mean_ms: f64,
}

impl FrameStats {
    /// A frame was processed in `ms` milliseconds (the mean is exponential, 5 % per frame, and
    /// starts at the first frame's time).
    pub fn processed(&mut self, ms: f64) {
        self.processed += 1;
        self.mean_ms = if self.processed == 1 { ms } else { 0.95 * self.mean_ms + 0.05 * ms };
    }

    /// A frame from `camera` was refused; returns what to warn about.
    pub fn refused(&mut self, camera: Camera, reason: &dyn std::fmt::Display) -> String {
        self.last_refusal = format!("{} camera: {reason}", camera.label());
        format!("a frame from the {} camera: {reason}", camera.label())
    }

    /// The mean time a frame took, ms (0 before any).
    pub fn mean_frame_ms(&self) -> f64 {
        self.mean_ms
    }
}

/// A face encoder that counts its encodings (the status's `recognitions`).
#[derive(Debug)]
pub struct Counting<E> {
    pub inner: E,
    pub count: u64,
}

impl<E> Counting<E> {
    pub fn new(inner: E) -> Self {
        Counting { inner, count: 0 }
    }
}

impl<E: FaceEncoder> FaceEncoder for Counting<E> {
    fn encode(&mut self, image: &image::RgbImage, face: &FaceBox) -> Result<Embedding, EncodeError> {
        self.count += 1;
        self.inner.encode(image, face)
    }

    fn model(&self) -> ModelInfo {
        self.inner.model()
    }
}

/// Why an enroll or forget request was not done, as its caller is answered. `S` is the error of
/// the gallery's save (the store's, which this crate does not know).
#[derive(Debug, thiserror::Error)]
pub enum RequestError<S: std::error::Error + 'static> {
    /// An enroll request came while another one was still collecting samples.
    #[error("an enrollment of {0} is already running")]
    Busy(String),
    /// The pipeline refused the enrollment (see [`EnrollRefusal`]).
    #[error("enrollment of {id} refused")]
    Refused {
        id: String,
        #[source]
        reason: EnrollRefusal,
    },
    /// A forget request for someone not enrolled.
    #[error("{0} is not in the gallery")]
    NotEnrolled(String),
    /// The gallery changed in memory but its file was not written (the old file is still there).
    #[error("the gallery was changed but not saved")]
    NotSaved(#[source] S),
}

/// What a successful enroll request is answered: the message and the number of new samples.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Enrolled {
    pub message: String,
    pub samples: u32,
}

/// The answer to the running enroll request that an event gives, if it ends it.
pub fn answer<S: std::error::Error>(event: &Event) -> Option<Result<Enrolled, RequestError<S>>> {
    match event {
        Event::EnrollDone { id, samples, total } => Some(Ok(Enrolled {
            message: format!("enrolled {id} from {samples} samples ({total} in all)"),
            samples: u32::try_from(*samples).unwrap_or(u32::MAX),
        })),
        Event::EnrollRefused { id, reason } => {
            Some(Err(RequestError::Refused { id: id.clone(), reason: reason.clone() }))
        }
        _ => None,
    }
}

/// The enroll request being served, with its reply handle `R` (a channel's sender, in the node):
/// one at a time, answered by the event that ends it.
#[derive(Debug)]
pub struct Pending<R> {
    running: Option<(String, R)>,
}

impl<R> Default for Pending<R> {
    fn default() -> Self {
        Pending { running: None }
    }
}

impl<R> Pending<R> {
    /// Takes a request for `id`; while another one runs, hands `reply` back with the refusal.
    pub fn begin<S: std::error::Error>(&mut self, id: &str, reply: R) -> Result<(), (R, RequestError<S>)> {
        match &self.running {
            Some((busy, _)) => Err((reply, RequestError::Busy(busy.clone()))),
            None => {
                self.running = Some((id.to_string(), reply));
                Ok(())
            }
        }
    }

    /// The reply handle and its answer, when `event` ends the running request.
    pub fn end<S: std::error::Error>(&mut self, event: &Event) -> Option<(R, Result<Enrolled, RequestError<S>>)> {
        let answer = answer(event)?;
        self.running.take().map(|(_, reply)| (reply, answer))
    }

    /// Who is being enrolled (empty: nobody).
    pub fn id(&self) -> &str {
        self.running.as_ref().map_or("", |(id, _)| id.as_str())
    }
}

/// The answer to a forget request for `id`, from its events and the gallery's save (`Ok` also
/// when nothing had to be saved).
pub fn forget_answer<S: std::error::Error>(
    id: &str,
    events: &[Event],
    saved: Result<(), S>,
) -> Result<String, RequestError<S>> {
    let existed = events.iter().any(|e| matches!(e, Event::Forgotten { existed: true, .. }));
    match (existed, saved) {
        (false, _) => Err(RequestError::NotEnrolled(id.to_string())),
        (true, Err(e)) => Err(RequestError::NotSaved(e)),
        (true, Ok(())) => Ok(format!("{id} forgotten; gallery saved")),
    }
}

/// How loud a log line is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Level {
    Info,
    Warn,
}

/// The log line an event deserves at `now`, if any (frames, faces, persons and refusals are
/// published or counted instead, and the gallery's save is logged by whoever saves it).
pub fn log_line(event: &Event, now: WallTime) -> Option<(Level, String)> {
    let line = match event {
        Event::TrackLost { camera, track, id } => (
            Level::Info,
            format!("{} camera: face track {track} ({}) lost", camera.label(), id.as_deref().unwrap_or(GUEST)),
        ),
        Event::EnrollStarted { id, until } => (Level::Info, format!("enrolling {id} for {:.1} s", *until - now)),
        Event::EnrollDone { id, samples, total } => {
            (Level::Info, format!("enrolled {id}: {samples} new samples, {total} in all"))
        }
        Event::EnrollRefused { id, reason } => (Level::Warn, format!("enrollment of {id} refused: {reason}")),
        Event::Forgotten { id, existed } => {
            (Level::Info, format!("forget {id}: {}", if *existed { "done" } else { "not enrolled" }))
        }
        _ => return None,
    };
    Some(line)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::face::DummyEncoder;
    use miro_rl_core::error::Chain;

    /// A save error for the tests.
    #[derive(Debug, PartialEq, thiserror::Error)]
    #[error("disk full")]
    struct DiskFull;

    fn w(t: f64) -> WallTime {
        WallTime::from_secs(t)
    }

    #[test]
    fn the_newest_frame_of_each_camera_wins_at_most_max_rate() {
        let mut q = FrameQueue::new(10.0); // one frame per camera every 0.1 s
        assert_eq!(q.next_due(), None);
        assert_eq!(q.take(Camera::Left, w(0.0)), None);
        q.push(Camera::Left, 1);
        q.push(Camera::Left, 2);
        q.push(Camera::Right, 10);
        assert!(q.next_due().is_some_and(|t| t.secs() <= 0.0));
        assert_eq!(q.take(Camera::Left, w(0.0)), Some(2), "the newest wins");
        assert_eq!(q.take(Camera::Right, w(0.01)), Some(10), "the cameras are paced apart");
        q.push(Camera::Left, 3);
        assert_eq!(q.take(Camera::Left, w(0.05)), None, "too soon");
        assert_eq!(q.next_due(), Some(w(0.1)));
        q.push(Camera::Left, 4);
        assert_eq!(q.take(Camera::Left, w(0.1)), Some(4));
        assert_eq!(q.take(Camera::Left, w(0.3)), None, "nothing waits");
        assert_eq!((q.arrived(), q.skipped()), (5, 2));
    }

    #[test]
    fn look_finds_the_ball_and_the_faces_and_refuses_bad_frames() {
        use crate::ball::BallConfig;
        use crate::face::ScriptedDetector;
        use crate::gallery::Gallery;
        use crate::pipeline::VisionConfig;
        use crate::synth::{render, BallPlacement, Scene};

        let enc = DummyEncoder::default();
        let gallery = Gallery::new(&enc.model());
        let mut vision = Vision::new(VisionConfig::default(), enc, ScriptedDetector::default(), gallery).unwrap();
        let mut ball = BallDetector::new(BallConfig::default());
        let limits = FrameLimits::default();
        let mut scene = Scene::new(640, 360);
        scene.balls.push(BallPlacement { centre: [400.0, 200.0], radius: 30.0, colour: BallPlacement::BLUE });
        let jpeg = encode_jpeg(&render(&scene), 90).unwrap();
        vision.detector_mut().set(&[FaceBox::new(100.0, 100.0, 60.0, 60.0)]);
        let frame = RawFrame { stamp: RosTime::from_secs(5.0), format: "jpeg".into(), data: jpeg };
        let mut out = Vec::new();
        let seen = look(&mut vision, &mut ball, &limits, Camera::Left, &frame, w(1.0), true, &mut out).unwrap();
        let b = seen.ball.expect("the ball");
        assert!((b.sighting.centre[0] - 400.0).abs() < 1.5 && (b.sighting.radius - 30.0).abs() < 1.5, "{b:?}");
        assert_eq!((seen.model.width, seen.model.height), (640, 360));
        assert!(seen.debug.as_ref().is_some_and(|d| d.starts_with(&[0xFF, 0xD8])));
        assert!(matches!(&out[..], [Event::Faces { faces, stamp, .. }] if faces.len() == 1 && stamp.secs() == 5.0));
        // Not asked for: no debug picture.
        out.clear();
        let seen = look(&mut vision, &mut ball, &limits, Camera::Left, &frame, w(1.1), false, &mut out).unwrap();
        assert!(seen.debug.is_none());
        // A wrong format or a truncated JPEG: refused, nothing reaches the pipeline.
        out.clear();
        let png = RawFrame { format: "png".into(), ..frame.clone() };
        assert!(look(&mut vision, &mut ball, &limits, Camera::Left, &png, w(1.2), false, &mut out).is_err());
        let cut = RawFrame { data: frame.data[..frame.data.len() / 3].to_vec(), ..frame };
        assert!(look(&mut vision, &mut ball, &limits, Camera::Left, &cut, w(1.3), false, &mut out).is_err());
        assert!(out.is_empty());
    }

    #[test]
    fn one_enroll_request_at_a_time_answered_by_the_event_that_ends_it() {
        let mut p = Pending::default();
        assert_eq!(p.id(), "");
        p.begin::<DiskFull>("bob", 1).unwrap();
        let (reply, e) = p.begin::<DiskFull>("carol", 2).unwrap_err();
        assert!(reply == 2 && matches!(&e, RequestError::Busy(b) if b == "bob"));
        assert_eq!(p.id(), "bob");
        assert!(p.end::<DiskFull>(&Event::GalleryChanged).is_none());
        let done = Event::EnrollDone { id: "bob".into(), samples: 3, total: 3 };
        let (reply, answer) = p.end::<DiskFull>(&done).unwrap();
        assert_eq!((reply, answer.unwrap().samples), (1, 3));
        assert_eq!(p.id(), "");
        // A refusal with no request running (the pipeline's own): nobody to answer.
        assert!(p.end::<DiskFull>(&Event::EnrollRefused { id: "x".into(), reason: EnrollRefusal::NoFace }).is_none());
    }

    #[test]
    fn eyes_wait_for_the_first_thing_due() {
        use crate::face::ScriptedDetector;
        use crate::gallery::Gallery;
        use crate::pipeline::VisionConfig;

        let enc = Counting::new(DummyEncoder::default());
        let gallery = Gallery::new(&enc.model());
        let cfg = VisionConfig { max_width: 800, ..VisionConfig::default() };
        let vision = Vision::new(cfg, enc, ScriptedDetector::default(), gallery).unwrap();
        let mut eyes: Eyes<DummyEncoder, (), ScriptedDetector> = Eyes::new(vision, BallConfig::default(), 10.0);
        assert_eq!(eyes.limits.max_width, 800);
        assert_eq!(eyes.wait(w(1.0), w(1.5), 0.2), 0.2, "at most max");
        assert!((eyes.wait(w(1.0), w(1.05), 0.2) - 0.05).abs() < 1e-9, "the other deadline");
        let frame = RawFrame { stamp: RosTime::from_secs(1.0), format: "jpeg".into(), data: vec![] };
        eyes.queue.push(Camera::Left, frame.clone());
        assert_eq!(eyes.wait(w(1.0), w(9.0), 0.2), 0.0, "a frame waits");
        let taken = eyes.queue.take(Camera::Left, w(1.0)).unwrap();
        assert!(eyes.look(Camera::Left, &taken, w(1.0), false, &mut Vec::new()).is_err(), "an empty JPEG");
        eyes.queue.push(Camera::Left, frame);
        assert!((eyes.wait(w(1.0), w(9.0), 0.2) - 0.1).abs() < 1e-9, "paced at max_rate");
    }

    #[test]
    fn stats_count_frames_and_keep_a_mean_and_the_last_refusal() {
        let mut s = FrameStats::default();
        assert_eq!(s.mean_frame_ms(), 0.0);
        s.processed(20.0);
        assert_eq!(s.mean_frame_ms(), 20.0);
        s.processed(40.0);
        assert!((s.mean_frame_ms() - 21.0).abs() < 1e-9);
        let warn = s.refused(Camera::Right, &"not a JPEG");
        assert_eq!(warn, "a frame from the right camera: not a JPEG");
        assert_eq!((s.processed, s.last_refusal.as_str()), (2, "right camera: not a JPEG"));
    }

    #[test]
    fn counting_counts_every_encoding() {
        let mut e = Counting::new(DummyEncoder::default());
        let img = image::RgbImage::new(40, 40);
        for _ in 0..3 {
            let _ = e.encode(&img, &FaceBox::new(5.0, 5.0, 20.0, 20.0));
        }
        assert_eq!(e.count, 3);
        assert_eq!(e.model(), DummyEncoder::default().model());
    }

    #[test]
    fn answers_and_log_lines_from_events() {
        let done = Event::EnrollDone { id: "bob".into(), samples: 5, total: 8 };
        let ok = answer::<DiskFull>(&done).unwrap().unwrap();
        assert_eq!(ok, Enrolled { message: "enrolled bob from 5 samples (8 in all)".into(), samples: 5 });
        let refused = Event::EnrollRefused { id: "bob".into(), reason: EnrollRefusal::NoFace };
        let e = answer::<DiskFull>(&refused).unwrap().unwrap_err();
        assert!(matches!(&e, RequestError::Refused { id, reason: EnrollRefusal::NoFace } if id == "bob"), "{e:?}");
        assert_eq!(Chain(&e).to_string(), "enrollment of bob refused: no face was seen");
        assert!(answer::<DiskFull>(&Event::GalleryChanged).is_none());
        assert_eq!(log_line(&refused, w(0.0)).unwrap().0, Level::Warn);
        let started = Event::EnrollStarted { id: "bob".into(), until: w(4.0) };
        assert_eq!(log_line(&started, w(1.0)), Some((Level::Info, "enrolling bob for 3.0 s".into())));
        let lost = Event::TrackLost { camera: Camera::Left, track: 3, id: None };
        assert_eq!(log_line(&lost, w(0.0)).unwrap().1, "left camera: face track 3 (_guest) lost");
        assert_eq!(log_line(&Event::GalleryChanged, w(0.0)), None);

        let forgot = [Event::Forgotten { id: "bob".into(), existed: true }, Event::GalleryChanged];
        assert_eq!(forget_answer("bob", &forgot, Ok::<(), DiskFull>(())).unwrap(), "bob forgotten; gallery saved");
        let e = forget_answer("bob", &forgot, Err(DiskFull)).unwrap_err();
        assert!(matches!(e, RequestError::NotSaved(DiskFull)));
        assert_eq!(Chain(&e).to_string(), "the gallery was changed but not saved: disk full");
        let none = [Event::Forgotten { id: "eve".into(), existed: false }];
        let e = forget_answer("eve", &none, Ok::<(), DiskFull>(())).unwrap_err();
        assert_eq!(e.to_string(), "eve is not in the gallery");
        assert_eq!(RequestError::<DiskFull>::Busy("bob".into()).to_string(), "an enrollment of bob is already running");
    }
}
