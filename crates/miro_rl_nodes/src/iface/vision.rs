//! The vision node's interface: its parameter struct ([`Params`], the whole `~` namespace), the
//! topics and services it uses ([`doc`]), and how its percepts become messages.

use std::path::{Path, PathBuf};
use std::sync::mpsc::{self, Sender};
use std::time::Duration;

use miro_face_dlib::LoadError;
use miro_rl_core::config::{check_range, join, ConfigError, Validate};
use miro_rl_core::error::Chain;
use miro_rl_core::time::RosTime;
use miro_rl_store::gallery::GalleryFileError;
use miro_vision::ball::{BallConfig, BallPercept};
use miro_vision::camera::CameraModel;
use miro_vision::face::{FaceDetect, FaceEncoder};
use miro_vision::gallery::GalleryError;
use miro_vision::pipeline::{Camera, FaceReport, VisionConfig};
use miro_vision::worker::{Enrolled, Eyes};
use serde::{Deserialize, Serialize};

use super::{topics, Dir, NodeDoc, Spec, TopicDoc};
use crate::common::{self, NodeError, Topic};
use crate::msgs::{miro_rl_msgs, sensor_msgs};

/// The vision node's params (`~...`); `config/vision.yaml` holds these defaults.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    /// The robot's name (empty: `$MIRO_ROBOT_NAME`, else `miro`); names its data folder.
    pub robot: String,
    /// The data folder (empty: `$ROS_HOME/miro_rl/<robot>`).
    pub data_dir: String,
    /// The gallery file (empty: `gallery.yaml` in the data folder).
    pub gallery: String,
    /// The face models' folder (empty: searched, see `miro_face_dlib::find_models_dir`).
    pub models: String,
    /// Hz: at most this many frames a second per camera are looked at (newest first; the rest skipped).
    pub max_rate: f64,
    /// Hz: `vision/status`.
    pub status_rate: f64,
    /// s: an `~enroll` request with duration 0 collects samples this long.
    pub enroll_duration: f64,
    /// The face pipeline: detector, tracks, enrollment, largest frame.
    pub vision: VisionConfig,
    /// The ball detector.
    pub ball: BallConfig,
}

impl Default for Params {
    fn default() -> Self {
        Params {
            robot: String::new(),
            data_dir: String::new(),
            gallery: String::new(),
            models: String::new(),
            max_rate: 10.0,
            status_rate: 1.0,
            enroll_duration: 3.0,
            vision: VisionConfig::default(),
            ball: BallConfig::default(),
        }
    }
}

impl Validate for Params {
    fn validate(&self, p: &str) -> Result<(), ConfigError> {
        check_range(p, "max_rate", self.max_rate, 0.0, 1000.0, true)?;
        check_range(p, "status_rate", self.status_rate, 0.0, 1000.0, true)?;
        check_range(p, "enroll_duration", self.enroll_duration, 0.0, self.vision.enroll.max_duration, true)?;
        self.vision.validate(&join(p, "vision"))?;
        self.ball.validate(&join(p, "ball"))
    }
}

/// `~enroll`: the one face in view becomes `id`; the gallery is saved atomically.
pub const ENROLL: Spec<miro_rl_msgs::Enroll> = Spec::private("enroll", "enroll the one face in view as an id");
/// `~forget`: a person leaves the gallery.
pub const FORGET: Spec<miro_rl_msgs::Forget> = Spec::private("forget", "delete a person from the gallery");
/// `~debug/compressed`: boxes, names and the ball drawn on the frame, only while someone listens.
pub const DEBUG: Spec<sensor_msgs::CompressedImage> =
    Spec::private("debug/compressed", "the frame with faces, names and the ball drawn (only while subscribed)");

/// The node's interface, as the docs show it.
pub fn doc() -> NodeDoc {
    NodeDoc::new::<Params>(
        "vision",
        vec![
            TopicDoc::topic(Dir::Subscribes, &topics::CAML),
            TopicDoc::topic(Dir::Subscribes, &topics::CAMR),
            TopicDoc::topic(Dir::Publishes, &topics::PERSON),
            TopicDoc::topic(Dir::Publishes, &topics::FACES),
            TopicDoc::topic(Dir::Publishes, &topics::BALL),
            TopicDoc::topic(Dir::Publishes, &topics::VISION_STATUS),
            TopicDoc::topic(Dir::Publishes, &DEBUG),
            TopicDoc::topic(Dir::Serves, &ENROLL),
            TopicDoc::topic(Dir::Serves, &FORGET),
        ],
    )
}

/// Why the vision node's worker cannot start (the node exits with it, and writes nothing).
#[derive(Debug, thiserror::Error)]
pub enum StartFailure {
    #[error("cannot load the face models")]
    Models(#[from] LoadError),
    #[error("refusing the gallery (the file is left as it is)")]
    Gallery(#[from] GalleryFileError),
    #[error("the gallery {} does not fit the face model", path.display())]
    Model { path: PathBuf, source: GalleryError },
}

/// The node's publishers, each from its declaration.
pub struct Topics {
    pub person: Topic<miro_rl_msgs::Person>,
    pub faces: Topic<miro_rl_msgs::Faces>,
    pub ball: Topic<miro_rl_msgs::Ball>,
    pub status: Topic<miro_rl_msgs::VisionStatus>,
    pub debug: Topic<sensor_msgs::CompressedImage>,
}

impl Topics {
    pub fn advertise(robot: &str) -> Result<Self, NodeError> {
        Ok(Topics {
            person: Topic::declared(&topics::PERSON, robot, 10)?,
            faces: Topic::declared(&topics::FACES, robot, 10)?,
            ball: Topic::declared(&topics::BALL, robot, 10)?,
            status: Topic::declared(&topics::VISION_STATUS, robot, 10)?,
            debug: Topic::declared(&DEBUG, robot, 2)?,
        })
    }
}

/// A `Person` message: `id` (an enrolled id or `_guest`) seen by `camera` in the frame stamped
/// `stamp`.
pub fn person_msg(camera: Camera, stamp: RosTime, id: &str, confidence: f32) -> miro_rl_msgs::Person {
    miro_rl_msgs::Person {
        header: common::header(stamp, camera.optical_frame()),
        id: id.to_string(),
        confidence: confidence.clamp(0.0, 1.0),
    }
}

/// The debug picture of one frame.
pub fn debug_msg(camera: Camera, stamp: RosTime, jpeg: Vec<u8>) -> sensor_msgs::CompressedImage {
    sensor_msgs::CompressedImage {
        header: common::header(stamp, camera.optical_frame()),
        format: "jpeg".into(),
        data: jpeg,
    }
}

/// Serves `spec` through a worker thread: each request becomes a job (`job`, with the channel its
/// answer comes back on) sent on `jobs`, and the answer the response (`respond`); no answer within
/// `wait` (or a worker that has stopped) is a failed call.
pub fn serve<S: rosrust::ServicePair, J: Send + 'static, T: Send + 'static>(
    spec: &Spec<S>,
    jobs: Sender<J>,
    wait: Duration,
    job: impl Fn(S::Request, Sender<T>) -> J + Send + Sync + 'static,
    respond: impl Fn(T) -> S::Response + Send + Sync + 'static,
) -> Result<rosrust::Service, NodeError> {
    let name = spec.resolve("");
    rosrust::service::<S, _>(&name, move |req| {
        let (tx, rx) = mpsc::channel();
        jobs.send(job(req, tx)).map_err(|_| "the worker has stopped")?;
        Ok(respond(rx.recv_timeout(wait).map_err(|_| "no answer from the worker")?))
    })
    .map_err(|e| NodeError::Advertise { topic: name.clone(), source: Box::new(e) })
}

/// The `~enroll` response to a request's answer (a refusal with its causes).
pub fn enroll_res<E: std::error::Error + 'static>(answer: Result<Enrolled, E>) -> miro_rl_msgs::EnrollRes {
    match answer {
        Ok(e) => miro_rl_msgs::EnrollRes { success: true, message: e.message, samples: e.samples },
        Err(e) => miro_rl_msgs::EnrollRes { success: false, message: Chain(&e).to_string(), samples: 0 },
    }
}

/// The `~forget` response to a request's answer.
pub fn forget_res<E: std::error::Error + 'static>(answer: Result<String, E>) -> miro_rl_msgs::ForgetRes {
    match answer {
        Ok(message) => miro_rl_msgs::ForgetRes { success: true, message },
        Err(e) => miro_rl_msgs::ForgetRes { success: false, message: Chain(&e).to_string() },
    }
}

/// The `vision/status` message, stamped `now`: the worker's counts (`refused`: every refused
/// frame), its gallery (and the file it is saved to).
pub fn status_msg<E: FaceEncoder, R, D: FaceDetect>(
    now: RosTime,
    eyes: &Eyes<E, R, D>,
    refused: u64,
    gallery: &Path,
) -> miro_rl_msgs::VisionStatus {
    miro_rl_msgs::VisionStatus {
        header: common::header(now, ""),
        frames: eyes.queue.arrived(),
        processed: eyes.stats.processed,
        refused,
        last_refusal: eyes.stats.last_refusal.clone(),
        tracks: eyes.vision.tracker().tracks().len() as u32,
        recognitions: eyes.vision.encoder().count,
        enrolled: eyes.vision.gallery().persons.keys().cloned().collect(),
        gallery: gallery.display().to_string(),
        enrolling: eyes.enrolling.id().to_string(),
        mean_frame_ms: eyes.stats.mean_frame_ms() as f32,
    }
}

/// One face of a `Faces` message (`threshold`: the gallery's).
pub fn face_msg(f: &FaceReport, model: &CameraModel, threshold: f32) -> miro_rl_msgs::Face {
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

/// The `Faces` message of one frame.
pub fn faces_msg(
    camera: Camera,
    stamp: RosTime,
    model: &CameraModel,
    faces: &[FaceReport],
    threshold: f32,
) -> miro_rl_msgs::Faces {
    miro_rl_msgs::Faces {
        header: common::header(stamp, camera.optical_frame()),
        camera: camera.label().into(),
        width: model.width,
        height: model.height,
        faces: faces.iter().map(|f| face_msg(f, model, threshold)).collect(),
    }
}

/// The `Ball` message of one frame (`seen` false, and the rest zero, when there is no ball).
pub fn ball_msg(camera: Camera, stamp: RosTime, model: &CameraModel, ball: Option<&BallPercept>) -> miro_rl_msgs::Ball {
    let mut m = miro_rl_msgs::Ball {
        header: common::header(stamp, camera.optical_frame()),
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_config_file_holds_the_defaults() {
        let text = include_str!("../../../../config/vision.yaml");
        let p: Params = miro_rl_core::config::from_yaml(text, "").unwrap();
        assert_eq!(p, Params::default());
        p.validate("").unwrap();
    }

    #[test]
    fn params_name_the_refused_key() {
        for (yaml, key) in [
            ("max_rate: 0.0\n", "max_rate"),
            ("status_rate: .nan\n", "status_rate"),
            ("enroll_duration: 100.0\n", "enroll_duration"),
            ("vision:\n  tracks:\n    lost_after: -1.0\n", "vision.tracks.lost_after"),
            ("ball:\n  min_fill: 2.0\n", "ball.min_fill"),
        ] {
            let e = miro_rl_core::config::from_yaml::<Params>(yaml, "").unwrap_err();
            assert_eq!(e.key, key, "{yaml}");
        }
        assert!(miro_rl_core::config::from_yaml::<Params>("max_rates: 1.0\n", "").is_err());
    }

    #[test]
    fn responses_carry_the_answer_or_the_refusal_with_its_causes() {
        use miro_vision::pipeline::EnrollRefusal;
        type E = miro_vision::worker::RequestError<std::io::Error>;
        let ok = enroll_res(Ok::<_, E>(Enrolled { message: "enrolled bob".into(), samples: 4 }));
        assert!(ok.success && ok.samples == 4 && ok.message == "enrolled bob");
        let no = enroll_res(Err::<Enrolled, _>(E::Refused { id: "bob".into(), reason: EnrollRefusal::NoFace }));
        assert!(!no.success && no.samples == 0);
        assert_eq!(no.message, "enrollment of bob refused: no face was seen");
        let e = E::NotSaved(std::io::Error::other("disk full"));
        let f = forget_res(Err::<String, _>(e));
        assert!(!f.success && f.message == "the gallery was changed but not saved: disk full", "{}", f.message);
        assert!(forget_res(Ok::<_, E>("bob forgotten".into())).success);
    }

    #[test]
    fn a_start_failure_says_what_and_why() {
        let e = StartFailure::from(LoadError::Missing { path: "/m/x.dat".into() });
        let text = miro_rl_core::error::Chain(&e).to_string();
        assert!(text.starts_with("cannot load the face models: /m/x.dat: missing"), "{text}");
        let e = StartFailure::Model { path: "/g.yaml".into(), source: GalleryError::Parse("bad".into()) };
        assert!(miro_rl_core::error::Chain(&e).to_string().starts_with("the gallery /g.yaml does not fit"), "{e}");
    }

    #[test]
    fn the_doc_lists_every_topic_and_service() {
        let d = doc();
        let names: Vec<&str> = d.topics.iter().map(|t| t.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "sensors/caml/compressed",
                "sensors/camr/compressed",
                "person",
                "faces",
                "ball",
                "vision/status",
                "~debug/compressed",
                "~enroll",
                "~forget"
            ]
        );
        assert!(d.params.iter().any(|(k, v)| k == "vision/tracks/lost_after" && v == "1.0"), "{:?}", d.params);
    }
}
