//! mock_cameras: the mock robot's two eyes. Renders JPEG frames on MiRo-E's camera topics from the
//! mock's world: the person in front of the robot (whoever `mock/present` names) as one of that
//! persona's real face photos, at a size and place that follow their distance and the robot's head
//! pose, and a blue ball on the floor, visible when it is in a camera's field of view. The geometry
//! is `miro_e::view`, the projection `miro_vision::camera::CameraModel` (the one the vision node
//! measures with) and the pixels `miro_vision::synth`. A separate process from mock_miro, so that
//! rendering and JPEG encoding never delay its 50 Hz sensor loop.
//!
//! Its params and topics are `miro_rl_nodes::iface::mock_cameras` (`mock/present` names the
//! persona in view, `mock/ball` says where mock_miro's world has the ball; with
//! `~person_view/walk` the person stays where they stood when they arrived and walks sideways).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Duration;

use miro_e::behaviour::Pose;
use miro_e::limits::JOINT_DEFAULT;
use miro_e::view::{Camera, CameraPose, PersonView};
use miro_rl_core::persona::Persona;
use miro_rl_nodes::common::{self, Shared, StartError, Topic};
use miro_rl_nodes::iface::mock_cameras::Params;
use miro_rl_nodes::iface::topics;
use miro_rl_nodes::msgs::{nav_msgs, sensor_msgs, std_msgs};
use miro_rl_store::load_config;
use miro_rl_store::photo::load_photo;
use miro_vision::camera::CameraModel;
use miro_vision::face::{DetectorConfig, FaceDetector};
use miro_vision::frame::encode_jpeg;
use miro_vision::stage::{stage, BallAt, PhotoAt, Portrait};
use miro_vision::synth::{render, Background, BallPlacement};
use rosrust::ros_info;

#[derive(Default)]
struct Seen {
    pose: Pose,
    joints: Option<[f64; 4]>,
    present: String,
    /// Where the body stood when the person in view arrived, and when (the node's clock).
    arrived: (Pose, f64),
    /// The ball on the floor (odometry frame), from `mock/ball`.
    ball: Option<[f64; 2]>,
}

fn photos_of(
    personas: &[String],
    face_dir: &Path,
    view: &PersonView,
) -> Result<BTreeMap<String, Vec<Portrait>>, StartError> {
    let mut out = BTreeMap::new();
    let mut detector = FaceDetector::new(DetectorConfig::default());
    for file in personas {
        let persona: Persona = load_config(Path::new(file))?;
        let mut photos = Vec::new();
        for name in &persona.faces {
            let path = if Path::new(name).is_absolute() { PathBuf::from(name) } else { face_dir.join(name) };
            photos.push(Portrait::new(&load_photo(&path)?, &mut detector, view.face_size, view.photo_height));
        }
        ros_info!("mock_cameras: {} shows {} photo(s)", persona.name, photos.len());
        out.insert(persona.name.clone(), photos);
    }
    Ok(out)
}

fn main() {
    common::run("mock_cameras", || {
        let p: Params = common::node_params()?;
        let (width, height, view, ball) = (p.width, p.height, p.person_view.clone(), p.ball);
        let face_dir = match p.face_dir.as_str() {
            "" => std::env::var("MIRO_RL_TEST_IMAGES").unwrap_or_default(),
            dir => dir.to_string(),
        };
        let photos = photos_of(&p.personas, Path::new(&face_dir), &view)?;

        let seen = Shared::new(Seen::default());
        let s = seen.clone();
        let _odom = common::subscribe(&topics::ODOM_RELATIVE, "", 2, move |m: nav_msgs::Odometry| {
            let q = m.pose.pose.orientation;
            let theta = (2.0 * (q.w * q.z + q.x * q.y)).atan2(1.0 - 2.0 * (q.y * q.y + q.z * q.z));
            s.lock().pose = Pose { x: m.pose.pose.position.x, y: m.pose.pose.position.y, theta };
        })?;
        let s = seen.clone();
        let _joints = common::subscribe(&topics::JOINTS_RELATIVE, "", 2, move |m: sensor_msgs::JointState| {
            if let [tilt, lift, yaw, pitch] = m.position[..] {
                s.lock().joints = Some([tilt, lift, yaw, pitch]);
            }
        })?;
        let s = seen.clone();
        let arrival_clock = common::Clock::start();
        let _present = common::subscribe(&topics::MOCK_PRESENT, "", 2, move |m: std_msgs::String| {
            let mut s = s.lock();
            if s.present != m.data {
                s.arrived = (s.pose, arrival_clock.now());
                s.present = m.data;
            }
        })?;
        let s = seen.clone();
        let _ball = common::subscribe(&topics::MOCK_BALL, "", 2, move |m: std_msgs::Float32MultiArray| {
            s.lock().ball = match m.data[..] {
                [x, y] if x.is_finite() && y.is_finite() => Some([x.into(), y.into()]),
                _ => None,
            };
        })?;
        let cams = [
            (Camera::Left, Topic::declared(&topics::CAML, "", 2)?),
            (Camera::Right, Topic::declared(&topics::CAMR, "", 2)?),
        ];
        let model = CameraModel::miro_e(width, height);
        let background = Background { seed: p.seed, ..Background::default() };
        ros_info!("mock_cameras: {width}x{height} at {} Hz, ball of {} m where mock/ball says", p.rate, ball.diameter);
        let clock = arrival_clock;
        let period = Duration::from_secs_f64(1.0 / p.rate);
        let mut next = std::time::Instant::now();
        while rosrust::is_ok() {
            let t = clock.now();
            let (pose, joints, present, arrived, ball_at) = {
                let s = seen.lock();
                (s.pose, s.joints.unwrap_or(JOINT_DEFAULT), s.present.clone(), s.arrived, s.ball)
            };
            // Walking: where they stood on arrival, `t` since then; else in front of the body now.
            let face = match view.walk {
                Some(_) => view.face_position(&arrived.0, t - arrived.1),
                None => view.face_position(&pose, t),
            };
            let stamp = common::ros_time();
            let shown = photos.get(&present).filter(|p| !p.is_empty());
            for (camera, topic) in &cams {
                let cam = CameraPose::of(*camera, &pose, &joints);
                let faces: Vec<PhotoAt> = shown
                    .map(|p| {
                        let portrait = &p[view.photo_index(t, p.len())];
                        PhotoAt { photo: &portrait.photo, at: cam.to_camera(face), height_m: portrait.height_m }
                    })
                    .into_iter()
                    .collect();
                let balls: Vec<BallAt> = ball_at
                    .map(|[x, y]| BallAt {
                        at: cam.to_camera([x, y, ball.diameter / 2.0]),
                        diameter_m: ball.diameter,
                        colour: BallPlacement::BLUE,
                    })
                    .into_iter()
                    .collect();
                let frame = render(&stage(&model, background, &faces, &balls));
                let data = encode_jpeg(&frame, p.jpeg_quality)?;
                topic.send(sensor_msgs::CompressedImage {
                    header: common::header(stamp, camera.optical_frame()),
                    format: "jpeg".into(),
                    data,
                });
            }
            next += period;
            let now = std::time::Instant::now();
            if next > now {
                std::thread::sleep(next - now);
            } else {
                next = now; // behind: drop the missed frames rather than burst
            }
        }
        Ok(())
    });
}
