//! The miro_bridge node's message work (its wiring is `src/bin/miro_bridge.rs`): MiRo-E's and
//! the percept nodes' messages as the controller's inputs, the controller's events as logs and
//! `behaviour/status`, and its frames as MiRo-E's control messages. The conversions take the
//! message's time as an argument (the caller takes it through `common::input_stamp`), so they
//! are pure and tested here.

use miro_e::arbiter::Arbiter;
use miro_e::behaviour::Command;
use miro_e::controller::{Controller, Event, Input};
use miro_e::limits::{check_voltage, JOINT_NAMES};
use miro_e::percept::{
    BallPercept, Camera, CliffReading, FacePercept, JointReading, OdomReading, SonarReading, SoundPercept,
};
use miro_e::safety::SafetyEvent;
use miro_e::touch::TouchEvent;
use miro_e::vocab::{Feed, SafetyStale, StatusEvent};
use miro_rl_core::freshness::{Freshness, Thresholds};
use miro_rl_core::time::{RosTime, WallTime};
use rosrust::{ros_info, ros_warn};

use crate::common::{self, NodeError, Topic};
use crate::iface::topics;
use crate::msgs::{geometry_msgs, miro2_msg, miro_rl_msgs, nav_msgs, sensor_msgs, std_msgs};

/// The battery voltage to relay, stamped `t` (the reading's own stamp, through
/// `common::input_stamp`), or why it is refused (not finite, or outside what MiRo-E can read).
pub fn voltage(m: &miro2_msg::BatteryState, t: RosTime) -> Result<miro_rl_msgs::BatteryVoltage, String> {
    check_voltage(f64::from(m.voltage))
        .map(|v| miro_rl_msgs::BatteryVoltage { header: common::header(t, ""), voltage: v as f32 })
        .map_err(|e| format!("battery reading (not relayed): {e}"))
}

/// A touch event decoded at `t` (MiRo-E's touch messages carry no stamp).
pub fn touch_event(e: TouchEvent, t: RosTime) -> miro_rl_msgs::TouchEvent {
    miro_rl_msgs::TouchEvent { header: common::header(t, ""), kind: e.label().into() }
}

/// The heading of a quaternion (rotation about z), radians.
pub fn yaw(q: &geometry_msgs::Quaternion) -> f64 {
    (2.0 * (q.w * q.z + q.x * q.y)).atan2(1.0 - 2.0 * (q.y * q.y + q.z * q.z))
}

pub fn odom(m: &nav_msgs::Odometry, t: RosTime) -> OdomReading {
    let p = &m.pose.pose;
    OdomReading { x: p.position.x, y: p.position.y, theta: yaw(&p.orientation), t }
}

/// `sensors/kinematic_joints`: tilt, lift, yaw, pitch.
pub fn joints(m: &sensor_msgs::JointState, t: RosTime) -> Result<JointReading, String> {
    match m.position[..] {
        [_, lift, yaw, pitch] => Ok(JointReading { lift, yaw, pitch, t }),
        _ => Err(format!("kinematic_joints: {} positions, expected 4", m.position.len())),
    }
}

/// `sensors/cliff`, which carries no stamp: `t` is when it arrived. A refused one is not fresh,
/// so a cliff stream of garbage goes stale and stops the wheels.
pub fn cliff(m: &std_msgs::Float32MultiArray, t: RosTime) -> Result<CliffReading, String> {
    match m.data[..] {
        [left, right] => Ok(CliffReading { left, right, t }),
        _ => Err(format!("cliff: {} values, expected 2", m.data.len())),
    }
}

pub fn sonar(m: &sensor_msgs::Range, t: RosTime) -> SonarReading {
    SonarReading { range: m.range, t }
}

pub fn camera(what: &str, name: &str) -> Result<Camera, String> {
    name.parse::<Camera>().map_err(|_| format!("{what} from camera {name:?} (expected left or right)"))
}

/// The ball, if it was seen (a range of 0, NaN or inf: no range).
pub fn ball(m: &miro_rl_msgs::Ball, t: RosTime) -> Result<Option<BallPercept>, String> {
    let camera = camera("ball", &m.camera)?;
    let range = f64::from(m.range);
    Ok(m.seen.then_some(BallPercept {
        camera,
        bearing: m.bearing.into(),
        elevation: m.elevation.into(),
        range_m: (range.is_finite() && range > 0.0).then_some(range),
        t,
    }))
}

/// The faces of one frame (an unnamed one goes by its track), each sized by its share of the
/// frame's width.
pub fn faces(m: &miro_rl_msgs::Faces, t: RosTime) -> Result<Vec<FacePercept>, String> {
    let camera = camera("faces", &m.camera)?;
    if m.faces.is_empty() {
        return Ok(vec![]);
    }
    if m.width == 0 {
        return Err("faces with a frame width of 0".into());
    }
    Ok(m.faces
        .iter()
        .map(|f| FacePercept {
            camera,
            bearing: f.bearing.into(),
            elevation: f.elevation.into(),
            size: (f64::from(f.bbox[2]) / f64::from(m.width)).clamp(0.0, 1.0),
            id: if f.id.is_empty() { format!("track{}", f.track) } else { f.id.clone() },
            t,
        })
        .collect())
}

pub fn sound(m: &miro_rl_msgs::Sound, t: RosTime) -> SoundPercept {
    SoundPercept { azimuth: m.azimuth.into(), confidence: m.confidence.into(), t }
}

/// The controller's inputs of one percept message, and whether the message refreshes its feed's
/// age on `behaviour/status` (a valid one does, "nothing seen" included; one the controller will
/// refuse does not).
#[derive(Debug, Clone, PartialEq)]
pub struct Percepts {
    pub inputs: Vec<Input>,
    pub fresh: bool,
}

pub fn ball_inputs(m: &miro_rl_msgs::Ball, t: RosTime) -> Result<Percepts, String> {
    Ok(match ball(m, t)? {
        None => Percepts { inputs: vec![], fresh: true },
        Some(b) => Percepts { fresh: b.check().is_ok(), inputs: vec![Input::Ball(b)] },
    })
}

pub fn face_inputs(m: &miro_rl_msgs::Faces, t: RosTime) -> Result<Percepts, String> {
    Ok(Percepts { inputs: faces(m, t)?.into_iter().map(Input::Face).collect(), fresh: true })
}

pub fn sound_inputs(m: &miro_rl_msgs::Sound, t: RosTime) -> Percepts {
    let s = sound(m, t);
    Percepts { fresh: s.check().is_ok(), inputs: vec![Input::Sound(s)] }
}

/// What the bridge keeps the age of, for `behaviour/status` (none of them stops anything: the
/// sensor streams' staleness is `Safety`'s).
pub fn ages_only() -> Thresholds<Feed> {
    let feeds = [Feed::EnergyDecision, Feed::EngagementAction, Feed::Faces, Feed::Ball, Feed::Sound];
    Thresholds(feeds.into_iter().map(|f| (f, None)).collect())
}

/// What `behaviour/status` reports besides the controller's state.
#[derive(Debug, Default)]
pub struct Report {
    pub last_outcome: String,
    pub last_success: bool,
    pub safety_event: String,
    pub rejected: u64,
}

impl Report {
    /// Keeps what `behaviour/status` reports of one of the controller's events: the status
    /// event to publish, or (`Err`) a refused input to count and warn about.
    pub fn note(&mut self, e: &Event) -> Result<StatusEvent, String> {
        Ok(match e {
            Event::Activity { .. } => StatusEvent::Activity,
            Event::Outcome(o) => {
                self.last_outcome = o.label().into();
                self.last_success = o.is_success();
                StatusEvent::Outcome
            }
            Event::Safety(s) => {
                self.safety_event = s.label().into();
                StatusEvent::Safety
            }
            Event::Rejected(e) => {
                self.rejected += 1;
                return Err(e.to_string());
            }
        })
    }

    /// A behaviour (re)started: no outcome yet.
    pub fn restarted(&mut self) {
        self.last_outcome.clear();
        self.last_success = false;
    }
}

/// Logs an outcome or a safety event (to /rosout).
pub fn log(e: &Event) {
    let s = match e {
        Event::Outcome(o) => {
            ros_info!("{}: {}", o.behaviour.label(), o.label());
            return;
        }
        Event::Safety(s) => s,
        _ => return,
    };
    let label = s.label();
    match *s {
        SafetyEvent::Recovered { .. }
        | SafetyEvent::CliffCleared
        | SafetyEvent::ObstacleCleared
        | SafetyEvent::MasterBack => {
            ros_info!("safety: {label}");
        }
        SafetyEvent::Stale { stream, age } => {
            let age = age.map_or("ever".to_string(), |a| format!("{a:.2} s"));
            ros_warn!("safety: no {} reading for {age}: wheels stopped", stream.label());
        }
        SafetyEvent::Cliff { left, right } => {
            ros_warn!("safety: no floor ahead (cliff {left:.2}, {right:.2}): no forward motion");
        }
        SafetyEvent::Obstacle { range } => {
            ros_warn!("safety: something {range:.2} m ahead: no forward motion");
        }
        SafetyEvent::MasterLost { age } => {
            ros_warn!("safety: the ROS master has not answered for {age:.1} s: wheels stopped");
        }
    }
}

/// `behaviour/status` at wall time `now`, stamped `stamp`.
pub fn status(
    ctl: &Controller,
    report: &Report,
    fresh: &Freshness<Feed, WallTime>,
    event: StatusEvent,
    now: WallTime,
    stamp: RosTime,
) -> miro_rl_msgs::BehaviourStatus {
    let safety = ctl.safety();
    let gate = safety.gate(now);
    let age = |f: Feed| fresh.age_or_inf(f, now) as f32;
    miro_rl_msgs::BehaviourStatus {
        header: common::header(stamp, ""),
        behaviour: ctl.behaviour().label().into(),
        activity: ctl.activity().label().into(),
        motion_state: ctl.motion().label().into(),
        event: event.label().into(),
        last_outcome: report.last_outcome.clone(),
        last_success: report.last_success,
        safety_event: report.safety_event.clone(),
        wheels_stopped: !gate.wheels,
        cliff: gate.cliff,
        obstacle: gate.obstacle.is_some_and(|r| r <= safety.config().sonar_stop),
        sonar_range: gate.obstacle.map_or(f32::INFINITY, |r| r as f32),
        stale: safety
            .stale(now)
            .map(SafetyStale::from)
            .chain(safety.master_lost(now).then_some(SafetyStale::Master))
            .map(|s| s.label().to_string())
            .collect(),
        rejected: report.rejected,
        energy_decision_age: age(Feed::EnergyDecision),
        engagement_action_age: age(Feed::EngagementAction),
        faces_age: age(Feed::Faces),
        ball_age: age(Feed::Ball),
        sound_age: age(Feed::Sound),
    }
}

/// `motion_state`, stamped `stamp`.
pub fn motion_state(ctl: &Controller, arbiter: &Arbiter, stamp: RosTime) -> miro_rl_msgs::MotionState {
    let behaviour = ctl.behaviour();
    miro_rl_msgs::MotionState {
        header: common::header(stamp, ""),
        behaviour: behaviour.label().into(),
        energy_mode: behaviour.energy_mode().label().into(),
        engagement_state: ctl.motion().label().into(),
        action_seq: arbiter.action_seq(behaviour),
        at_dock: ctl.at_dock(),
    }
}

/// What the bridge publishes: the suite's topics and MiRo-E's control topics.
pub struct Outputs {
    pub voltage: Topic<miro_rl_msgs::BatteryVoltage>,
    pub touch: Topic<miro_rl_msgs::TouchEvent>,
    pub motion: Topic<miro_rl_msgs::MotionState>,
    pub status: Topic<miro_rl_msgs::BehaviourStatus>,
    pub control: Control,
}

impl Outputs {
    pub fn new(robot: &str) -> Result<Self, NodeError> {
        Ok(Outputs {
            voltage: Topic::declared(&topics::BATTERY_VOLTAGE, robot, 10)?,
            touch: Topic::declared(&topics::TOUCH, robot, 50)?,
            motion: Topic::declared(&topics::MOTION_STATE, robot, 10)?,
            status: Topic::declared(&topics::BEHAVIOUR_STATUS, robot, 50)?,
            control: Control::new(robot)?,
        })
    }
}

/// Polls the ROS master every `period` seconds (0: never) on a thread of its own and hands each
/// answer (`true`) or silence to `answered`; the controller's safety stops the wheels while the
/// master is gone: without a master nothing of the suite can re-register, so the robot should not
/// drive.
pub fn watch_master(period: f64, answered: impl Fn(bool) + Send + 'static) {
    if period <= 0.0 {
        return;
    }
    let (master, caller) = (rosrust::api::resolve::master(), rosrust::name());
    let period = std::time::Duration::from_secs_f64(period);
    std::thread::spawn(move || {
        while rosrust::is_ok() {
            answered(crate::supervise::xmlrpc::ros_call(&master, "getPid", &[caller.as_str().into()], period).is_ok());
            std::thread::sleep(period); // pacing the polls, not waiting for anything
        }
    });
}

/// MiRo-E's control topics.
pub struct Control {
    pub cmd_vel: Topic<geometry_msgs::TwistStamped>,
    joints: Topic<sensor_msgs::JointState>,
    cosmetic: Topic<std_msgs::Float32MultiArray>,
    illum: Topic<std_msgs::UInt32MultiArray>,
}

impl Control {
    pub fn new(robot: &str) -> Result<Self, NodeError> {
        Ok(Control {
            cmd_vel: Topic::declared(&topics::CONTROL_CMD_VEL, robot, 5)?,
            joints: Topic::declared(&topics::CONTROL_JOINTS, robot, 5)?,
            cosmetic: Topic::declared(&topics::CONTROL_COSMETIC, robot, 5)?,
            illum: Topic::declared(&topics::CONTROL_ILLUM, robot, 5)?,
        })
    }

    /// One frame, stamped `stamp`.
    pub fn send(&self, c: &Command, stamp: RosTime) {
        self.cmd_vel.send(twist(c.linear, c.angular, stamp));
        self.joints.send(sensor_msgs::JointState {
            header: common::header(stamp, ""),
            name: JOINT_NAMES.iter().map(|s| s.to_string()).collect(),
            position: c.joints.to_vec(),
            ..Default::default()
        });
        self.cosmetic.send(std_msgs::Float32MultiArray {
            data: c.cosmetic.iter().map(|x| *x as f32).collect(),
            ..Default::default()
        });
        self.illum.send(std_msgs::UInt32MultiArray { data: c.illum.to_vec(), ..Default::default() });
    }
}

/// A wheel command stamped `stamp`.
pub fn twist(linear: f64, angular: f64, stamp: RosTime) -> geometry_msgs::TwistStamped {
    let mut twist = geometry_msgs::TwistStamped { header: common::header(stamp, ""), ..Default::default() };
    twist.twist.linear.x = linear;
    twist.twist.angular.z = angular;
    twist
}

#[cfg(test)]
mod tests {
    use super::*;

    const T: RosTime = RosTime::from_secs(12.5);

    #[test]
    fn a_sane_voltage_is_relayed_with_its_stamp_and_an_absurd_one_refused() {
        let m = miro2_msg::BatteryState { voltage: 4.9, ..Default::default() };
        let v = voltage(&m, T).unwrap();
        assert_eq!((v.voltage, v.header.stamp.seconds()), (4.9, 12.5));
        for bad in [f32::NAN, f32::INFINITY, -4.8, 0.0, 250.0] {
            let m = miro2_msg::BatteryState { voltage: bad, ..Default::default() };
            assert!(voltage(&m, T).unwrap_err().starts_with("battery reading (not relayed)"), "{bad}");
        }
        let e = touch_event(TouchEvent::EndSignal, T);
        assert_eq!((e.kind.as_str(), e.header.stamp.seconds()), ("end_signal", 12.5));
    }

    #[test]
    fn odometry_heading_comes_from_the_quaternion() {
        let mut m = nav_msgs::Odometry::default();
        let a: f64 = 0.7;
        m.pose.pose.orientation.z = (a / 2.0).sin();
        m.pose.pose.orientation.w = (a / 2.0).cos();
        m.pose.pose.position.x = 1.5;
        let o = odom(&m, T);
        assert!((o.theta - a).abs() < 1e-12 && o.x == 1.5 && o.t == T, "{o:?}");
    }

    #[test]
    fn arrays_of_the_wrong_length_are_refused_with_what_was_wrong() {
        let j = sensor_msgs::JointState { position: vec![0.0, 0.1, 0.2, 0.3], ..Default::default() };
        assert_eq!(joints(&j, T).unwrap(), JointReading { lift: 0.1, yaw: 0.2, pitch: 0.3, t: T });
        let j = sensor_msgs::JointState { position: vec![0.0; 3], ..Default::default() };
        assert_eq!(joints(&j, T).unwrap_err(), "kinematic_joints: 3 positions, expected 4");
        let c = std_msgs::Float32MultiArray { data: vec![0.5, 0.6], ..Default::default() };
        assert_eq!(cliff(&c, T).unwrap(), CliffReading { left: 0.5, right: 0.6, t: T });
        let c = std_msgs::Float32MultiArray { data: vec![0.5], ..Default::default() };
        assert_eq!(cliff(&c, T).unwrap_err(), "cliff: 1 values, expected 2");
    }

    #[test]
    fn a_ball_is_placed_with_a_range_only_when_it_has_one() {
        let mut m =
            miro_rl_msgs::Ball { camera: "left".into(), seen: true, bearing: 0.2, range: 0.0, ..Default::default() };
        let b = ball(&m, T).unwrap().unwrap();
        assert_eq!((b.camera, b.range_m, b.t), (Camera::Left, None, T));
        m.range = 0.6;
        assert!((ball(&m, T).unwrap().unwrap().range_m.unwrap() - 0.6).abs() < 1e-6);
        m.range = f32::INFINITY;
        assert_eq!(ball(&m, T).unwrap().unwrap().range_m, None);
        m.seen = false;
        assert_eq!(ball(&m, T).unwrap(), None);
        m.camera = "middle".into();
        assert!(ball(&m, T).unwrap_err().contains("\"middle\""));
    }

    #[test]
    fn percept_messages_refresh_their_feed_only_when_valid() {
        let m = miro_rl_msgs::Ball { camera: "left".into(), seen: false, ..Default::default() };
        assert_eq!(ball_inputs(&m, T).unwrap(), Percepts { inputs: vec![], fresh: true });
        let m = miro_rl_msgs::Ball { camera: "left".into(), seen: true, bearing: f32::NAN, ..Default::default() };
        let p = ball_inputs(&m, T).unwrap();
        assert_eq!((p.inputs.len(), p.fresh), (1, false), "handed over (and refused there), not fresh");
        let m = miro_rl_msgs::Sound { azimuth: 0.3, confidence: 0.8, ..Default::default() };
        assert!(sound_inputs(&m, T).fresh);
        let m = miro_rl_msgs::Sound { azimuth: 0.3, confidence: 7.0, ..Default::default() };
        assert!(!sound_inputs(&m, T).fresh);
        let m = miro_rl_msgs::Faces {
            camera: "left".into(),
            width: 0,
            faces: vec![Default::default()],
            ..Default::default()
        };
        assert!(face_inputs(&m, T).is_err());
    }

    #[test]
    fn faces_are_sized_by_the_frame_and_named_by_track_when_unknown() {
        let face = |id: &str, track: u32, w: f32| miro_rl_msgs::Face {
            id: id.into(),
            track,
            bbox: [0.0, 0.0, w, w],
            bearing: 0.1,
            ..Default::default()
        };
        let mut m = miro_rl_msgs::Faces { camera: "right".into(), width: 640, ..Default::default() };
        assert_eq!(faces(&m, T).unwrap(), vec![]);
        m.faces = vec![face("alice", 1, 160.0), face("", 7, 2000.0)];
        let f = faces(&m, T).unwrap();
        assert_eq!((f[0].id.as_str(), f[0].size, f[0].camera), ("alice", 0.25, Camera::Right));
        assert_eq!((f[1].id.as_str(), f[1].size), ("track7", 1.0));
        m.width = 0;
        assert!(faces(&m, T).is_err());
    }

    #[test]
    fn refused_inputs_are_counted_and_outcomes_kept() {
        let mut r = Report::default();
        let bad = miro_e::percept::SoundPercept { azimuth: f64::NAN, confidence: 0.5, t: T }.check().unwrap_err();
        assert!(r.note(&Event::Rejected(bad)).is_err());
        assert_eq!(r.rejected, 1);
        let o = miro_e::controller::Outcome {
            behaviour: miro_e::behaviour::Behaviour::TrackBall,
            result: miro_e::controller::OutcomeResult::Success(miro_e::controller::Success::BallReached),
        };
        assert_eq!(r.note(&Event::Outcome(o)), Ok(StatusEvent::Outcome));
        assert_eq!((r.last_outcome.as_str(), r.last_success), ("ball_reached", true));
        r.restarted();
        assert_eq!((r.last_outcome.as_str(), r.last_success), ("", false));
        let t = twist(0.1, -0.2, T);
        assert_eq!((t.twist.linear.x, t.twist.angular.z, t.header.stamp.seconds()), (0.1, -0.2, 12.5));
    }
}
