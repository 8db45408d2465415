//! vision: MiRo-E's eyes. Reads both cameras, finds and recognises faces against a gallery of
//! enrolled people, finds the ball, and says what it sees. A thin shell over `miro_vision`
//! (decode, detection, tracks, identities, ball) and `miro_face_dlib` (the face encoder): one worker
//! thread owns the pipeline and takes the newest frame of each camera (older ones are skipped, so
//! the node keeps up at any frame rate), at most `~max_rate` frames a second per camera.
//!
//! Subscribes `sensors/caml/compressed`, `sensors/camr/compressed` (sensor_msgs/CompressedImage;
//! relative names, so in the robot's namespace they are MiRo-E's own camera topics). Publishes
//! `person` (miro_rl_msgs/Person: an enrolled person in view, or `_guest` for a face that matches no
//! one), `faces` (Faces, every processed frame), `ball` (Ball, every processed frame),
//! `vision/status` (VisionStatus, latched, at `~status_rate`) and `~debug/compressed` (boxes, names
//! and the ball drawn on the frame, only while someone subscribes). Services `~enroll` (the one face
//! in view becomes `id`; the gallery is saved atomically) and `~forget`.

use std::path::{Path, PathBuf};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError, Sender};
use std::time::{Duration, Instant};

use image::RgbImage;
use miro_face_dlib::{find_models_dir, DlibEncoder};
use miro_rl_core::engagement::GUEST;
use miro_rl_nodes::common::{self, config_section, param, Clock, NodeError, Refusals, StartError, Topic};
use miro_rl_nodes::msgs::{miro_rl_msgs, sensor_msgs, std_msgs};
use miro_rl_store::gallery::{load_gallery_if_present, save_gallery};
use miro_vision::annotate::annotate;
use miro_vision::ball::{BallConfig, BallDetector, BallPercept};
use miro_vision::camera::CameraModel;
use miro_vision::face::{Embedding, EncodeError, FaceBox, FaceEncoder, ModelInfo};
use miro_vision::frame::{check_format, decode_jpeg, encode_jpeg, FrameLimits};
use miro_vision::gallery::Gallery;
use miro_vision::pipeline::{Camera, EnrollConfig, Event, FaceReport, Input, Vision, VisionConfig};
use rosrust::{ros_info, ros_warn};

type EnrollReply = Sender<Result<(String, u32), String>>;

/// What the callbacks hand the worker.
enum Job {
    Frame(Camera, sensor_msgs::CompressedImage),
    Enroll(String, f64, EnrollReply),
    Forget(String, Sender<Result<String, String>>),
}

/// The face encoder, counting its encodings for the status.
struct Counted {
    inner: DlibEncoder,
    count: u64,
}

impl FaceEncoder for Counted {
    fn encode(&mut self, image: &RgbImage, face: &FaceBox) -> Result<Embedding, EncodeError> {
        self.count += 1;
        self.inner.encode(image, face)
    }

    fn model(&self) -> ModelInfo {
        self.inner.model()
    }
}

#[derive(Clone)]
struct Settings {
    vision: VisionConfig,
    ball: BallConfig,
    models: PathBuf,
    gallery: PathBuf,
    min_interval: f64,
    status_period: f64,
    enroll_duration: f64,
}

struct Topics {
    person: Topic<miro_rl_msgs::Person>,
    faces: Topic<miro_rl_msgs::Faces>,
    ball: Topic<miro_rl_msgs::Ball>,
    status: Topic<miro_rl_msgs::VisionStatus>,
    debug: Topic<sensor_msgs::CompressedImage>,
}

struct Worker {
    clock: Clock,
    vision: Vision<Counted>,
    ball: BallDetector,
    limits: FrameLimits,
    gallery_path: PathBuf,
    topics: Topics,
    refused: Refusals,
    last_refusal: String,
    frames: u64,
    processed: u64,
    frame_ms: f64,
    min_interval: f64,
    last_processed: [f64; 2],
    enroll_reply: Option<(String, EnrollReply)>,
}

fn stamp_secs(t: rosrust::Time) -> f64 {
    t.sec as f64 + t.nsec as f64 * 1e-9
}

fn header(stamp: f64, camera: Camera) -> std_msgs::Header {
    let frame_id = camera.optical_frame();
    std_msgs::Header {
        seq: 0,
        stamp: rosrust::Time::from_nanos((stamp.max(0.0) * 1e9) as i64),
        frame_id: frame_id.into(),
    }
}

fn slot(camera: Camera) -> usize {
    match camera {
        Camera::Left => 0,
        Camera::Right => 1,
    }
}

fn face_msg(f: &FaceReport, model: &CameraModel, threshold: f32) -> miro_rl_msgs::Face {
    let (cx, cy) = f.bbox.centre();
    let (bearing, elevation) = model.pixel_to_direction([cx as f64, cy as f64]);
    miro_rl_msgs::Face {
        bbox: [f.bbox.x, f.bbox.y, f.bbox.w, f.bbox.h],
        score: f.score as f32,
        track: f.track as u32,
        id: if f.recognised { f.label().to_string() } else { String::new() },
        distance: if f.distance.is_finite() { f.distance } else { f32::NAN },
        threshold,
        confidence: if f.id.is_some() { f.confidence } else { 0.0 },
        bearing: bearing as f32,
        elevation: elevation as f32,
    }
}

impl Worker {
    fn run(mut self, jobs: Receiver<Job>, status_period: f64) {
        let mut next_status = 0.0;
        let mut latest: [Option<sensor_msgs::CompressedImage>; 2] = [None, None];
        let mut events = Vec::new();
        while rosrust::is_ok() {
            let now = self.clock.now();
            let wake = [self.vision.deadline(), Some(next_status)].into_iter().flatten().fold(now + 0.2, f64::min);
            match jobs.recv_timeout(Duration::from_secs_f64((wake - now).clamp(0.0, 0.2))) {
                Ok(job) => self.take(job, &mut latest, &mut events),
                Err(RecvTimeoutError::Timeout) => {}
                Err(RecvTimeoutError::Disconnected) => break,
            }
            // Only the newest frame of each camera is kept; older ones are skipped.
            while let Ok(job) = jobs.try_recv() {
                self.take(job, &mut latest, &mut events);
            }
            for camera in [Camera::Left, Camera::Right] {
                let now = self.clock.now();
                if now - self.last_processed[slot(camera)] >= self.min_interval {
                    if let Some(msg) = latest[slot(camera)].take() {
                        self.last_processed[slot(camera)] = now;
                        self.frame(camera, msg, &mut events);
                    }
                }
            }
            let now = self.clock.now();
            self.vision.handle(Input::Tick, now, &mut events);
            let _ = self.publish(&mut events, None); // a failed save is logged there
            if now >= next_status {
                self.status();
                next_status = now + status_period;
            }
        }
    }

    fn take(&mut self, job: Job, latest: &mut [Option<sensor_msgs::CompressedImage>; 2], events: &mut Vec<Event>) {
        let now = self.clock.now();
        match job {
            Job::Frame(camera, msg) => {
                self.frames += 1;
                latest[slot(camera)] = Some(msg);
            }
            Job::Enroll(id, duration, reply) => {
                if let Some((busy, _)) = &self.enroll_reply {
                    let _ = reply.send(Err(format!("an enrollment of {busy} is already running")));
                    return;
                }
                self.enroll_reply = Some((id.clone(), reply));
                self.vision.handle(Input::Enroll { id, duration }, now, events);
                let _ = self.publish(events, None); // a failed save is logged there
            }
            Job::Forget(id, reply) => {
                self.vision.handle(Input::Forget { id: id.clone() }, now, events);
                let existed = events.iter().any(|e| matches!(e, Event::Forgotten { existed: true, .. }));
                let saved = self.publish(events, None);
                let _ = reply.send(match (existed, saved) {
                    (false, _) => Err(format!("{id} is not in the gallery")),
                    (true, Err(e)) => Err(e),
                    (true, Ok(())) => Ok(format!("{id} forgotten; gallery saved")),
                });
                self.status();
            }
        }
    }

    fn frame(&mut self, camera: Camera, msg: sensor_msgs::CompressedImage, events: &mut Vec<Event>) {
        let t0 = Instant::now();
        let stamp = stamp_secs(msg.header.stamp);
        let image = match check_format(&msg.format).and_then(|_| decode_jpeg(&msg.data, &self.limits)) {
            Ok(image) => image,
            Err(e) => {
                self.last_refusal = format!("{} camera: {e}", camera.label());
                self.refused.refuse(format!("a frame from the {} camera: {e}", camera.label()));
                return;
            }
        };
        self.processed += 1;
        let model = CameraModel::miro_e(image.width(), image.height());
        let ball = self.ball.detect(&image).and_then(|s| BallPercept::new(s, &model, self.ball.config().diameter_m));
        self.topics.ball.send(self.ball_msg(camera, stamp, &model, ball.as_ref()));
        let debug = self.topics.debug.subscribers() > 0;
        let keep = debug.then(|| image.clone());
        self.vision.handle(Input::Frame { camera, stamp, image }, self.clock.now(), events);
        let faces: Vec<FaceReport> = events
            .iter()
            .filter_map(|e| match e {
                Event::Faces { faces, .. } => Some(faces.clone()),
                _ => None,
            })
            .flatten()
            .collect();
        let _ = self.publish(events, Some(&model));
        if let Some(mut image) = keep {
            annotate(&mut image, &faces, ball.as_ref().map(|b| &b.sighting));
            if let Ok(data) = encode_jpeg(&image, 75) {
                self.topics.debug.send(sensor_msgs::CompressedImage {
                    header: header(stamp, camera),
                    format: "jpeg".into(),
                    data,
                });
            }
        }
        let ms = t0.elapsed().as_secs_f64() * 1e3;
        self.frame_ms = if self.processed == 1 { ms } else { 0.95 * self.frame_ms + 0.05 * ms };
    }

    fn ball_msg(
        &self,
        camera: Camera,
        stamp: f64,
        model: &CameraModel,
        ball: Option<&BallPercept>,
    ) -> miro_rl_msgs::Ball {
        let mut m = miro_rl_msgs::Ball {
            header: header(stamp, camera),
            camera: camera.label().into(),
            width: model.width,
            height: model.height,
            ..Default::default()
        };
        if let Some(p) = ball {
            m.seen = true;
            m.centre = p.sighting.centre;
            m.radius = p.sighting.radius;
            m.score = p.sighting.score;
            m.bearing = p.bearing as f32;
            m.elevation = p.elevation as f32;
            m.range = p.range as f32;
        }
        m
    }

    /// Publishes (and clears) the pipeline's events; saves the gallery when it changed (the error,
    /// if the save failed).
    fn publish(&mut self, events: &mut Vec<Event>, model: Option<&CameraModel>) -> Result<(), String> {
        let mut saved = Ok(());
        let threshold = self.vision.gallery().threshold;
        for e in events.drain(..) {
            match e {
                Event::Faces { camera, stamp, width, height, faces } => {
                    let model = model.copied().unwrap_or_else(|| CameraModel::miro_e(width, height));
                    let faces = faces.iter().map(|f| face_msg(f, &model, threshold)).collect();
                    self.topics.faces.send(miro_rl_msgs::Faces {
                        header: header(stamp, camera),
                        camera: camera.label().into(),
                        width,
                        height,
                        faces,
                    });
                }
                Event::PersonSeen { camera, stamp, id, confidence, .. } => self.person(stamp, camera, &id, confidence),
                Event::TrackLost { camera, track, id } => {
                    ros_info!(
                        "{} camera: face track {track} ({}) lost",
                        camera.label(),
                        id.as_deref().unwrap_or(GUEST)
                    );
                }
                Event::EnrollStarted { id, until } => {
                    ros_info!("enrolling {id} for {:.1} s", until - self.clock.now());
                }
                Event::EnrollProgress { .. } => {}
                Event::EnrollDone { id, samples, total } => {
                    ros_info!("enrolled {id}: {samples} new samples, {total} in all");
                    if let Some((_, reply)) = self.enroll_reply.take() {
                        let _ = reply.send(Ok((
                            format!("enrolled {id} from {samples} samples ({total} in all)"),
                            samples as u32,
                        )));
                    }
                }
                Event::EnrollRefused { id, reason } => {
                    ros_warn!("enrollment of {id} refused: {reason}");
                    if let Some((_, reply)) = self.enroll_reply.take() {
                        let _ = reply.send(Err(format!("enrollment of {id} refused: {reason}")));
                    }
                }
                Event::Forgotten { id, existed } => {
                    ros_info!("forget {id}: {}", if existed { "done" } else { "not enrolled" });
                }
                Event::GalleryChanged => {
                    saved = save_gallery(&self.gallery_path, self.vision.gallery()).map_err(|e| {
                        let text = format!("cannot save the gallery {}: {e}", self.gallery_path.display());
                        ros_warn!("{text}");
                        text
                    });
                    if saved.is_ok() {
                        ros_info!("gallery saved: {}", self.gallery_path.display());
                    }
                }
                Event::FrameRefused { camera, reason, .. } => {
                    self.last_refusal = format!("{} camera: {reason}", camera.label());
                    self.refused.refuse(format!("a frame from the {} camera: {reason}", camera.label()));
                }
                Event::EncodeFailed { camera, track, error } => {
                    rosrust::ros_warn_throttle!(5.0, "{} camera, track {track}: {error}", camera.label());
                }
            }
        }
        saved
    }

    fn person(&self, stamp: f64, camera: Camera, id: &str, confidence: f32) {
        self.topics.person.send(miro_rl_msgs::Person {
            header: header(stamp, camera),
            id: id.to_string(),
            confidence: confidence.clamp(0.0, 1.0),
        });
    }

    fn status(&self) {
        let gallery = self.vision.gallery();
        self.topics.status.send(miro_rl_msgs::VisionStatus {
            header: std_msgs::Header { stamp: rosrust::now(), ..Default::default() },
            frames: self.frames,
            processed: self.processed,
            refused: self.refused.count(),
            last_refusal: self.last_refusal.clone(),
            tracks: self.vision.tracker().tracks().len() as u32,
            recognitions: self.vision.encoder().count,
            enrolled: gallery.persons.keys().cloned().collect(),
            gallery: self.gallery_path.display().to_string(),
            enrolling: self.enroll_reply.as_ref().map(|(id, _)| id.clone()).unwrap_or_default(),
            mean_frame_ms: self.frame_ms as f32,
        });
    }
}

fn settings() -> Result<Settings, StartError> {
    let vision: VisionConfig = config_section("~vision", "vision")?;
    let ball: BallConfig = config_section("~ball", "ball")?;
    let models: String = param("~models", String::new())?;
    let models = find_models_dir((!models.is_empty()).then(|| Path::new(&models)))?;
    let gallery: String = param("~gallery", String::new())?;
    let gallery = if gallery.is_empty() { common::data_dir()?.join("gallery.yaml") } else { PathBuf::from(gallery) };
    let max_rate: f64 = param("~max_rate", 10.0)?;
    let status_rate: f64 = param("~status_rate", 1.0)?;
    let enroll_duration: f64 = param("~enroll_duration", 3.0)?;
    for (name, v) in [("~max_rate", max_rate), ("~status_rate", status_rate), ("~enroll_duration", enroll_duration)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(
                NodeError::BadParam { name: common::resolved(name), problem: format!("{v} must be positive") }.into()
            );
        }
    }
    Ok(Settings {
        vision,
        ball,
        models,
        gallery,
        min_interval: 1.0 / max_rate,
        status_period: 1.0 / status_rate,
        enroll_duration,
    })
}

/// Loads the models and the gallery and builds the pipeline (on the worker's thread: the face
/// detector is not `Send`).
fn worker(s: &Settings) -> Result<Worker, String> {
    let encoder = DlibEncoder::open(&s.models).map_err(|e| format!("cannot load the face models: {e}"))?;
    let model = encoder.model();
    let gallery = match load_gallery_if_present(&s.gallery) {
        Ok(Some(g)) => g,
        Ok(None) => {
            ros_warn!("no gallery at {}: nobody is enrolled yet, every face is {GUEST}", s.gallery.display());
            Gallery::new(&model)
        }
        Err(e) => return Err(format!("refusing the gallery {} (left as it is): {e}", s.gallery.display())),
    };
    let n = gallery.persons.len();
    let vision = Vision::with_rustface(s.vision.clone(), Counted { inner: encoder, count: 0 }, gallery)
        .map_err(|e| format!("the gallery {} does not fit the face model: {e}", s.gallery.display()))?;
    ros_info!("vision: models from {}, gallery {} ({n} enrolled)", s.models.display(), s.gallery.display());
    Ok(Worker {
        clock: Clock::start(),
        vision,
        ball: BallDetector::new(s.ball.clone()),
        limits: FrameLimits {
            max_width: s.vision.max_width,
            max_height: s.vision.max_height,
            ..FrameLimits::default()
        },
        gallery_path: s.gallery.clone(),
        topics: Topics {
            person: Topic::new("person", 10).map_err(|e| e.to_string())?,
            faces: Topic::new("faces", 10).map_err(|e| e.to_string())?,
            ball: Topic::new("ball", 10).map_err(|e| e.to_string())?,
            status: Topic::latched("vision/status").map_err(|e| e.to_string())?,
            debug: Topic::new("~debug/compressed", 2).map_err(|e| e.to_string())?,
        },
        refused: Refusals::default(),
        last_refusal: String::new(),
        frames: 0,
        processed: 0,
        frame_ms: 0.0,
        min_interval: s.min_interval,
        last_processed: [f64::NEG_INFINITY; 2],
        enroll_reply: None,
    })
}

fn main() {
    common::run("vision", || {
        let s = settings()?;
        let (jobs, rx) = mpsc::channel::<Job>();
        let (ready_tx, ready_rx) = mpsc::channel::<Result<(), String>>();
        let status_period = s.status_period;
        let thread = {
            let s = s.clone();
            std::thread::spawn(move || match worker(&s) {
                Ok(w) => {
                    let _ = ready_tx.send(Ok(()));
                    w.run(rx, status_period);
                }
                Err(e) => {
                    let _ = ready_tx.send(Err(e));
                }
            })
        };
        ready_rx.recv().map_err(|_| "the vision worker stopped while starting")??;
        let mut subscriptions = Vec::new();
        for (topic, camera) in [("sensors/caml/compressed", Camera::Left), ("sensors/camr/compressed", Camera::Right)] {
            let jobs = jobs.clone();
            subscriptions.push(rosrust::subscribe(topic, 2, move |m: sensor_msgs::CompressedImage| {
                let _ = jobs.send(Job::Frame(camera, m));
            })?);
        }
        let enroll_default = s.enroll_duration;
        // However long a request asks for (NaN, infinite, huge: the pipeline refuses those), the
        // wait for the answer is the longest enrollment allowed plus a margin.
        let enroll_wait = s.vision.enroll.reply_timeout(30.0);
        let enroll_jobs = jobs.clone();
        let _enroll = rosrust::service::<miro_rl_msgs::Enroll, _>("~enroll", move |req| {
            let (tx, rx) = mpsc::channel();
            let duration = EnrollConfig::requested_duration(req.duration, enroll_default);
            enroll_jobs.send(Job::Enroll(req.id, duration, tx)).map_err(|_| "the vision worker has stopped")?;
            let reply = rx.recv_timeout(enroll_wait).map_err(|_| "no answer from the vision worker")?;
            Ok(match reply {
                Ok((message, samples)) => miro_rl_msgs::EnrollRes { success: true, message, samples },
                Err(message) => miro_rl_msgs::EnrollRes { success: false, message, samples: 0 },
            })
        })?;
        let forget_jobs = jobs.clone();
        let _forget = rosrust::service::<miro_rl_msgs::Forget, _>("~forget", move |req| {
            let (tx, rx) = mpsc::channel();
            forget_jobs.send(Job::Forget(req.id, tx)).map_err(|_| "the vision worker has stopped")?;
            let reply = rx.recv_timeout(Duration::from_secs(10)).map_err(|_| "no answer from the vision worker")?;
            Ok(match reply {
                Ok(message) => miro_rl_msgs::ForgetRes { success: true, message },
                Err(message) => miro_rl_msgs::ForgetRes { success: false, message },
            })
        })?;
        drop(jobs);
        rosrust::spin();
        drop(subscriptions);
        let _ = thread.join();
        Ok(())
    });
}
