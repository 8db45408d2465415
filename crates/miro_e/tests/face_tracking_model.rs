//! The face_tracking rostest's setting in the pure controller, to see where its bound comes from
//! (tests/face_tracking.test): alice's face 0.4 m from the cameras and 0.12 m above them, still
//! for 6 s, then walking 0.4 m to the robot's right at 0.04 m/s; each camera's frames at 15 Hz,
//! interleaved, a share `keep` of them processed (the vision node under load), delivered 0.5-1.5
//! x `latency` late, with a uniform bearing error of `noise` degrees; the head moves at once to
//! what the controller commands (as mock_miro does). The metric is the rostest's: the best
//! message's head-relative error in each half-second bin from the first hold.
//!
//! Measured (8 seeds each): all bins within 8 deg with every frame processed; 84-97 % at a
//! third of the frames, 66-91 % at a sixth; the median message error 3-12 deg (CI: 10-13). The
//! two cameras put the face 7 deg either side of the head's axis (view.rs), the controller follows
//! the latest message, so the head hops between the two estimates and a bin passes only if it
//! holds a message from the camera whose estimate the head is on: the pass rate follows the
//! vision node's frame rate, not the tolerance.
//!
//! Run: `cargo test -p miro_e --test face_tracking_model -- --ignored --nocapture`.
use miro_e::behaviour::{Behaviour, Pose};
use miro_e::controller::{Controller, ControllerConfig, Input};
use miro_e::percept::{CameraAxis, CliffReading, FacePercept, JointReading, OdomReading, SonarReading};
use miro_e::view::{Camera, CameraPose, CAMERA_FORWARD};
use miro_rl_core::time::{RosTime, WallTime};
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

fn run(noise_deg: f64, latency: f64, seed: u64, keep: f64) -> (f64, f64, f64) {
    let deg = std::f64::consts::PI / 180.0;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut ctl = Controller::new(ControllerConfig::default()).unwrap();
    let mut pose = Pose { x: 0.0, y: 0.0, theta: 0.0 };
    let mut joints = miro_e::limits::JOINT_DEFAULT;
    let dt = 0.02;
    let mut ev = vec![];
    let face0 = [CAMERA_FORWARD + 0.4, 0.0, 0.42];
    let mut queue: Vec<(f64, FacePercept)> = vec![];
    let mut msgs: Vec<(f64, f64)> = vec![]; // (t, error)
    let mut held_at = None;
    let total = 1.0 + 6.0 + 10.0 + 3.0;
    let mut t = 0.0;
    let mut frame_k = 0u64;
    ctl.handle(Input::SetBehaviour(Behaviour::DetectFace), WallTime::from_secs(0.0), &mut ev);
    while t < total {
        let (w, r) = (WallTime::from_secs(t), RosTime::from_secs(t));
        ctl.handle(Input::Odom(OdomReading { x: pose.x, y: pose.y, theta: pose.theta, t: r }), w, &mut ev);
        ctl.handle(Input::Joints(JointReading { lift: joints[1], yaw: joints[2], pitch: joints[3], t: r }), w, &mut ev);
        ctl.handle(Input::Cliff(CliffReading { left: 0.9, right: 0.9, t: r }), w, &mut ev);
        ctl.handle(Input::Sonar(SonarReading { range: f32::INFINITY, t: r }), w, &mut ev);
        // Cameras: 15 Hz each, interleaved; the face present from t = 1.
        while (frame_k as f64) / 30.0 <= t + 1e-9 {
            let tc = frame_k as f64 / 30.0;
            let camera = if frame_k.is_multiple_of(2) { Camera::Left } else { Camera::Right };
            frame_k += 1;
            if tc < 1.0 || rng.gen::<f64>() > keep {
                continue;
            }
            let walk = ((tc - 1.0 - 6.0).max(0.0) * 0.04).min(0.4);
            let face = [face0[0], face0[1] - walk, face0[2]];
            let cam = CameraPose::of(camera, &pose, &joints);
            let p = cam.to_camera(face);
            let bearing = p[1].atan2(p[0]) + noise_deg * deg * (rng.gen::<f64>() * 2.0 - 1.0);
            let elevation = p[2].atan2(p[0].hypot(p[1]));
            if bearing.abs() > 60.0 * deg || elevation.abs() > 44.0 * deg || p[0] <= 0.0 {
                continue;
            }
            let f =
                FacePercept { camera, bearing, elevation, size: 0.3, id: "alice".into(), t: RosTime::from_secs(tc) };
            let jitter = latency * (0.5 + rng.gen::<f64>());
            queue.push((tc + jitter, f));
        }
        let (due, later): (Vec<_>, Vec<_>) = queue.drain(..).partition(|(at, _)| *at <= t + 1e-9);
        queue = later;
        for (_, f) in due {
            msgs.push((t, (f.bearing + f.camera.offset()).abs()));
            ctl.handle(Input::Face(f), w, &mut ev);
        }
        ctl.handle(Input::Tick, w, &mut ev);
        if held_at.is_none() && ctl.activity() == miro_e::controller::Activity::HoldingFace {
            held_at = Some(t);
        }
        let c = ctl.control(w);
        pose.theta += c.angular * dt;
        joints = c.joints; // the mock applies head commands at once
        t += dt;
    }
    let h = held_at.expect("held");
    let mut bins = std::collections::BTreeMap::new();
    let mut errs = vec![];
    for (tm, e) in msgs {
        if tm < h {
            continue;
        }
        let k = ((tm - h) / 0.5) as i64;
        let b = bins.entry(k).or_insert(f64::INFINITY);
        *b = f64::min(*b, e);
        errs.push(e);
    }
    errs.sort_by(f64::total_cmp);
    let n = bins.len() as f64;
    let g8 = bins.values().filter(|e| **e < 8.0 * deg).count() as f64 / n;
    let g10 = bins.values().filter(|e| **e < 10.0 * deg).count() as f64 / n;
    (g8, g10, errs[errs.len() / 2] / deg)
}

#[test]
#[ignore = "a measurement, not a check: prints the bin pass rates"]
fn face_tracking_geometry() {
    for (noise, keep) in [(0.0, 1.0), (2.0, 1.0), (2.0, 0.5), (2.0, 0.3), (4.0, 0.3), (2.0, 0.15)] {
        for latency in [0.15, 0.3] {
            let rs: Vec<_> = (0..8).map(|s| run(noise, latency, s, keep)).collect();
            let f = |i: usize| rs.iter().map(|r| [r.0, r.1, r.2][i]).collect::<Vec<_>>();
            println!(
                "noise {noise} keep {keep} latency {latency}: within 8: {:.2?} within 10: {:.2?} median msg err {:.1?}",
                f(0),
                f(1),
                f(2)
            );
        }
    }
}
