//! vision: MiRo-E's eyes. Reads both cameras, finds and recognises faces against a gallery of
//! enrolled people, finds the ball, and says what it sees. Wiring only: the params, topics and
//! messages are `miro_rl_nodes::iface::vision`, the frame queue, answers and log lines
//! `miro_vision::worker`, the looking `miro_vision` (decode, ball, faces, tracks, identities) and
//! `miro_face_dlib` (the face encoder). One worker thread owns the pipeline (the face detector is
//! not `Send`); the camera callbacks only hand it frames, of which it keeps the newest per camera.

use std::path::{Path, PathBuf};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError, Sender};
use std::time::{Duration, Instant};

use miro_face_dlib::{find_models_dir, DlibEncoder};
use miro_rl_core::engagement::GUEST;
use miro_rl_core::error::Chain;
use miro_rl_nodes::common::{self, Clock, Refusals};
use miro_rl_nodes::iface::topics;
use miro_rl_nodes::iface::vision::{self as iface, Params, StartFailure, Topics};
use miro_rl_nodes::msgs::{miro_rl_msgs, sensor_msgs};
use miro_rl_store::gallery::{load_gallery_if_present, save_gallery, GalleryFileError};
use miro_vision::gallery::Gallery;
use miro_vision::pipeline::{Camera, EnrollConfig, Event, Input, Vision};
use miro_vision::worker::{self, Counting, Enrolled, Eyes, Level, RawFrame};
use rosrust::msg::rosgraph_msgs::Log;
use rosrust::{ros_info, ros_warn};

type RequestError = worker::RequestError<GalleryFileError>;
type Reply<T> = Sender<Result<T, RequestError>>;

/// What the callbacks hand the worker.
enum Job {
    Frame(Camera, RawFrame),
    Enroll(String, f64, Reply<Enrolled>),
    Forget(String, Reply<String>),
}

struct Worker {
    clock: Clock,
    eyes: Eyes<DlibEncoder, Reply<Enrolled>>,
    refused: Refusals,
    gallery: PathBuf,
    topics: Topics,
    status_period: f64,
}

impl Worker {
    /// Loads the models and the gallery (refused, and left as it is, when it is not valid).
    fn start(p: &Params, topics: Topics, gallery: PathBuf) -> Result<Self, StartFailure> {
        let models = find_models_dir((!p.models.is_empty()).then(|| Path::new(&p.models)))?;
        let encoder = Counting::new(DlibEncoder::open(&models)?);
        let g = load_gallery_if_present(&gallery)?.unwrap_or_else(|| {
            ros_warn!("no gallery at {}: nobody is enrolled yet, every face is {GUEST}", gallery.display());
            Gallery::new(&DlibEncoder::model_info())
        });
        let n = g.persons.len();
        ros_info!("vision: models from {}, gallery {} ({n} enrolled)", models.display(), gallery.display());
        let vision = Vision::with_rustface(p.vision.clone(), encoder, g)
            .map_err(|source| StartFailure::Model { path: gallery.clone(), source })?;
        let eyes = Eyes::new(vision, p.ball.clone(), p.max_rate);
        Ok(Worker {
            clock: Clock::start(),
            eyes,
            refused: Refusals::default(),
            gallery,
            topics,
            status_period: 1.0 / p.status_rate,
        })
    }

    fn run(mut self, jobs: Receiver<Job>) {
        let mut next_status = self.clock.wall();
        let mut events = Vec::new();
        while rosrust::is_ok() {
            let wait = self.eyes.wait(self.clock.wall(), next_status, 0.2);
            match jobs.recv_timeout(Duration::from_secs_f64(wait)) {
                Ok(job) => self.take(job, &mut events),
                Err(RecvTimeoutError::Timeout) => {}
                Err(RecvTimeoutError::Disconnected) => break,
            }
            while let Ok(job) = jobs.try_recv() {
                self.take(job, &mut events);
            }
            for camera in Camera::ALL {
                if let Some(frame) = self.eyes.queue.take(camera, self.clock.wall()) {
                    self.frame(camera, &frame, &mut events);
                }
            }
            let now = self.clock.wall();
            self.eyes.vision.handle(Input::Tick, now, &mut events);
            let _ = self.publish(&mut events); // a failed save is logged there
            if now >= next_status {
                self.status();
                next_status = now + self.status_period;
            }
        }
    }

    fn take(&mut self, job: Job, events: &mut Vec<Event>) {
        let now = self.clock.wall();
        match job {
            Job::Frame(camera, frame) => self.eyes.queue.push(camera, frame),
            Job::Enroll(id, duration, reply) => match self.eyes.enrolling.begin(&id, reply) {
                Err((reply, busy)) => drop(reply.send(Err(busy))),
                Ok(()) => {
                    self.eyes.vision.handle(Input::Enroll { id, duration }, now, events);
                    let _ = self.publish(events); // a failed save is logged there
                }
            },
            Job::Forget(id, reply) => {
                self.eyes.vision.handle(Input::Forget { id: id.clone() }, now, events);
                let answer = worker::forget_answer(&id, events, Ok(()));
                let saved = self.publish(events).map_err(RequestError::NotSaved);
                let _ = reply.send(answer.and_then(|message| saved.map(|_| message)));
                self.status();
            }
        }
    }

    fn frame(&mut self, camera: Camera, frame: &RawFrame, events: &mut Vec<Event>) {
        let t0 = Instant::now();
        let debug = self.topics.debug.subscribers() > 0;
        match self.eyes.look(camera, frame, self.clock.wall(), debug, events) {
            Ok(seen) => {
                self.topics.ball.send(iface::ball_msg(camera, frame.stamp, &seen.model, seen.ball.as_ref()));
                let threshold = self.eyes.vision.gallery().threshold;
                for e in events.iter() {
                    if let Event::Faces { camera, stamp, faces, .. } = e {
                        self.topics.faces.send(iface::faces_msg(*camera, *stamp, &seen.model, faces, threshold));
                    }
                }
                if let Some(jpeg) = seen.debug {
                    self.topics.debug.send(iface::debug_msg(camera, frame.stamp, jpeg));
                }
                self.eyes.stats.processed(t0.elapsed().as_secs_f64() * 1e3);
            }
            Err(e) => self.refused.refuse(self.eyes.stats.refused(camera, &e)),
        }
        let _ = self.publish(events);
    }

    /// Acts on (and clears) the pipeline's events; saves the gallery when it changed (the save's
    /// error, if it failed). `Faces` are published by [`Self::frame`], which knows the camera model.
    fn publish(&mut self, events: &mut Vec<Event>) -> Result<(), GalleryFileError> {
        let mut saved = Ok(());
        let now = self.clock.wall();
        for e in events.drain(..) {
            if let Some((level, line)) = worker::log_line(&e, now) {
                let level = if level == Level::Warn { Log::WARN } else { Log::INFO };
                rosrust::log(level, line, file!(), line!());
            }
            if let Some((reply, answer)) = self.eyes.enrolling.end(&e) {
                let _ = reply.send(answer);
            }
            match e {
                Event::PersonSeen { camera, stamp, id, confidence, .. } => {
                    self.topics.person.send(iface::person_msg(camera, stamp, &id, confidence))
                }
                Event::GalleryChanged => {
                    saved = save_gallery(&self.gallery, self.eyes.vision.gallery());
                    if let Err(e) = &saved {
                        ros_warn!("{}", Chain(e));
                    } else {
                        ros_info!("gallery saved: {}", self.gallery.display());
                    }
                }
                Event::FrameRefused { camera, reason, .. } => {
                    self.refused.refuse(self.eyes.stats.refused(camera, &reason))
                }
                Event::EncodeFailed { camera, track, error } => {
                    rosrust::ros_warn_throttle!(5.0, "{} camera, track {track}: {error}", camera.label());
                }
                _ => {}
            }
        }
        saved
    }

    fn status(&self) {
        let now = common::ros_time();
        self.topics.status.send(iface::status_msg(now, &self.eyes, self.refused.count(), &self.gallery));
    }
}

fn main() {
    common::run("vision", || {
        let p: Params = common::node_params()?;
        let robot = common::robot_name()?;
        let gallery =
            if p.gallery.is_empty() { common::data_dir()?.join("gallery.yaml") } else { p.gallery.clone().into() };
        let (jobs, rx) = mpsc::channel::<Job>();
        let (ready_tx, ready_rx) = mpsc::channel::<Result<(), StartFailure>>();
        let (params, topics) = (p.clone(), Topics::advertise(&robot)?);
        // The pipeline is built on the worker's thread: the face detector is not `Send`.
        let thread = std::thread::spawn(move || match Worker::start(&params, topics, gallery) {
            Ok(w) => {
                let _ = ready_tx.send(Ok(()));
                w.run(rx);
            }
            Err(e) => drop(ready_tx.send(Err(e))),
        });
        ready_rx.recv().map_err(|_| "the vision worker stopped while starting")??;
        let mut subscriptions = Vec::new();
        for (spec, camera) in [(&topics::CAML, Camera::Left), (&topics::CAMR, Camera::Right)] {
            let jobs = jobs.clone();
            subscriptions.push(common::subscribe(spec, "", 2, move |m: sensor_msgs::CompressedImage| {
                let stamp = common::input_stamp(m.header.stamp, "a camera frame");
                let frame = RawFrame { stamp, format: m.format, data: m.data };
                let _ = jobs.send(Job::Frame(camera, frame));
            })?);
        }
        let enroll_default = p.enroll_duration;
        // However long a request asks for (NaN, infinite, huge: the pipeline refuses those), the
        // wait for the answer is the longest enrollment allowed plus a margin.
        let _enroll = iface::serve(
            &iface::ENROLL,
            jobs.clone(),
            p.vision.enroll.reply_timeout(30.0),
            move |req: miro_rl_msgs::EnrollReq, tx| {
                Job::Enroll(req.id, EnrollConfig::requested_duration(req.duration, enroll_default), tx)
            },
            iface::enroll_res,
        )?;
        let _forget = iface::serve(
            &iface::FORGET,
            jobs.clone(),
            Duration::from_secs(10),
            |req: miro_rl_msgs::ForgetReq, tx| Job::Forget(req.id, tx),
            iface::forget_res,
        )?;
        drop(jobs);
        rosrust::spin();
        drop(subscriptions);
        let _ = thread.join();
        Ok(())
    });
}
