//! miro_bridge: the only node that knows MiRo-E's topics. Turns the robot's sensors into the
//! suite's topics (battery voltage, touch events) and carries out the learners' decisions as
//! closed-loop behaviours (`miro_e::controller::Controller`) on the robot's control topics;
//! reports what the robot is doing.
//!
//! Subscribes `/<robot>/sensors/battery` (miro2_msg/BatteryState), `/<robot>/sensors/touch_head`
//! and `touch_body` (std_msgs/UInt16), `/<robot>/sensors/{odom, kinematic_joints, cliff, sonar}`
//! (nav_msgs/Odometry, sensor_msgs/JointState, std_msgs/Float32MultiArray, sensor_msgs/Range),
//! the percepts `ball` (miro_rl_msgs/Ball), `faces` (miro_rl_msgs/Faces) and `sound`
//! (miro_rl_msgs/Sound), and `energy/decision`, `engagement/action`.
//! Publishes `battery_voltage` (miro_rl_msgs/BatteryVoltage), `touch` (TouchEvent), `motion_state`
//! (MotionState: the controller's percept-based motion state), `behaviour/status`
//! (BehaviourStatus: on every activity, outcome and safety change, and at `~status_rate`), and
//! `/<robot>/control/{cmd_vel, kinematic_joints, cosmetic_joints, illum}` at `~control_rate`.
//!
//! Params: `~control_rate`, `~motion_rate`, `~status_rate`, `~action_timeout`, `~master_period`
//! (s between polls of the ROS master; the wheels stop after `~controller/safety/master_timeout`
//! without an answer; 0: no watch), `~touch/...`,
//! `~dock/...` (config/dock.yaml, shared with the mock) and `~controller/...` (every key of
//! `miro_e::controller::ControllerConfig` but `dock`; config/bridge.yaml).

use miro_e::behaviour::{Behaviour, Command, DockConfig};
use miro_e::controller::{Controller, ControllerConfig, Event, Input};
use miro_e::limits::{check_voltage, JOINT_NAMES};
use miro_e::percept::{
    BallPercept, Camera, CliffReading, FacePercept, JointReading, OdomReading, SonarReading, SoundPercept,
};
use miro_e::safety::SafetyEvent;
use miro_e::touch::{TouchConfig, TouchDecoder, TouchEvent, UndefinedBits};
use miro_e::vocab::{EnergyAction, EngageAction, Feed, SafetyStale, StatusEvent, Vocab};
use miro_rl_core::freshness::{Freshness, Thresholds};
use miro_rl_core::time::WallTime;
use miro_rl_nodes::common::{self, param, Clock, Refusals, Shared, StartError, Topic};
use miro_rl_nodes::msgs::{geometry_msgs, miro2_msg, miro_rl_msgs, nav_msgs, sensor_msgs, std_msgs};
use miro_rl_nodes::supervise::xmlrpc;
use rosrust::{ros_info, ros_warn};

/// What `behaviour/status` reports besides the controller's state.
#[derive(Debug, Default)]
struct Report {
    last_outcome: String,
    last_success: bool,
    safety_event: String,
    rejected: u64,
}

struct Bridge {
    clock: Clock,
    touch: TouchDecoder,
    ctl: Controller,
    events: Vec<Event>,
    go_to_dock: bool,
    action: Option<(u64, EngageAction, f64)>,
    action_timeout: f64,
    behaviour_since: f64,
    report: Report,
    /// The motion state changed since it was last published.
    motion_changed: bool,
    refused: Refusals,
    /// The ages of the decisions acted on and of the percepts (the node's clock; ages only).
    fresh: Freshness<Feed, WallTime>,
    voltage_pub: Topic<miro_rl_msgs::BatteryVoltage>,
    touch_pub: Topic<miro_rl_msgs::TouchEvent>,
    motion_pub: Topic<miro_rl_msgs::MotionState>,
    status_pub: Topic<miro_rl_msgs::BehaviourStatus>,
    control: Control,
}

/// MiRo-E's control topics.
struct Control {
    cmd_vel: Topic<geometry_msgs::TwistStamped>,
    joints: Topic<sensor_msgs::JointState>,
    cosmetic: Topic<std_msgs::Float32MultiArray>,
    illum: Topic<std_msgs::UInt32MultiArray>,
}

impl Control {
    fn new(robot: &str) -> Result<Self, common::NodeError> {
        let c = |t: &str| format!("/{robot}/control/{t}");
        Ok(Control {
            cmd_vel: Topic::new(&c("cmd_vel"), 5)?,
            joints: Topic::new(&c("kinematic_joints"), 5)?,
            cosmetic: Topic::new(&c("cosmetic_joints"), 5)?,
            illum: Topic::new(&c("illum"), 5)?,
        })
    }

    fn send(&self, c: &Command) {
        let mut twist = geometry_msgs::TwistStamped::default();
        twist.header.stamp = rosrust::now();
        twist.twist.linear.x = c.linear;
        twist.twist.angular.z = c.angular;
        self.cmd_vel.send(twist);
        self.joints.send(sensor_msgs::JointState {
            header: common::header_now(""),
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

/// A message's stamp in seconds (ROS time), or the time now when it carries none (0): percepts
/// and odometry are placed against each other on this clock.
fn stamp_of(h: &std_msgs::Header) -> f64 {
    if h.stamp.nanos() == 0 {
        rosrust::now().seconds()
    } else {
        h.stamp.seconds()
    }
}

impl Bridge {
    fn publish_touch(&mut self, r: Result<Option<TouchEvent>, UndefinedBits>) {
        match r {
            Ok(Some(e)) => {
                // Stamped when decoded: MiRo-E's touch messages (std_msgs/UInt16) carry no stamp.
                self.touch_pub.send(miro_rl_msgs::TouchEvent { header: common::header_now(""), kind: e.label().into() })
            }
            Ok(None) => {}
            Err(e) => self.refused.refuse(format_args!("touch reading: {e}")),
        }
    }

    fn on_battery(&mut self, volts: f32) {
        match check_voltage(f64::from(volts)) {
            Ok(v) => self
                .voltage_pub
                .send(miro_rl_msgs::BatteryVoltage { header: common::header_now(""), voltage: v as f32 }),
            Err(e) => self.refused.refuse(format_args!("battery reading (not relayed): {e}")),
        }
    }

    fn on_touch(&mut self, head: bool, bits: u16) {
        let now = self.clock.now();
        let r = if head { self.touch.head(bits, now) } else { self.touch.body(bits, now) };
        self.publish_touch(r);
    }

    /// Hands the controller one input that arrived now and reports what it answered.
    fn feed(&mut self, input: Input) {
        let now = self.clock.now();
        self.feed_at(input, now);
    }

    fn feed_at(&mut self, input: Input, now: f64) {
        self.ctl.handle(input, now, &mut self.events);
        for e in std::mem::take(&mut self.events) {
            let kind = match e {
                Event::Activity { .. } => {
                    self.motion_changed = true;
                    StatusEvent::Activity
                }
                Event::Outcome(o) => {
                    ros_info!("{}: {}", o.behaviour.label(), o.label());
                    self.report.last_outcome = o.label().into();
                    self.report.last_success = o.is_success();
                    StatusEvent::Outcome
                }
                Event::Safety(s) => {
                    let label = s.label();
                    match s {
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
                    self.report.safety_event = label.into();
                    StatusEvent::Safety
                }
                Event::Rejected(e) => {
                    self.report.rejected += 1;
                    self.refused.refuse(format_args!("{e}"));
                    continue;
                }
            };
            self.publish_status(kind, now);
        }
    }

    fn publish_status(&self, event: StatusEvent, now: f64) {
        let gate = self.ctl.safety().gate(now);
        let stop = self.ctl.safety().config().sonar_stop;
        self.status_pub.send(miro_rl_msgs::BehaviourStatus {
            header: std_msgs::Header { stamp: rosrust::now(), ..Default::default() },
            behaviour: self.ctl.behaviour().label().into(),
            activity: self.ctl.activity().label().into(),
            motion_state: self.ctl.motion().label().into(),
            event: event.label().into(),
            last_outcome: self.report.last_outcome.clone(),
            last_success: self.report.last_success,
            safety_event: self.report.safety_event.clone(),
            wheels_stopped: !gate.wheels,
            cliff: gate.cliff,
            obstacle: gate.obstacle.is_some_and(|r| r <= stop),
            sonar_range: gate.obstacle.map_or(f32::INFINITY, |r| r as f32),
            stale: self
                .ctl
                .safety()
                .stale(now)
                .map(SafetyStale::from)
                .chain(self.ctl.safety().master_lost(now).then_some(SafetyStale::Master))
                .map(|s| s.label().to_string())
                .collect(),
            rejected: self.report.rejected,
            energy_decision_age: self.fresh.age_or_inf(Feed::EnergyDecision, WallTime::from_secs(now)) as f32,
            engagement_action_age: self.fresh.age_or_inf(Feed::EngagementAction, WallTime::from_secs(now)) as f32,
            faces_age: self.fresh.age_or_inf(Feed::Faces, WallTime::from_secs(now)) as f32,
            ball_age: self.fresh.age_or_inf(Feed::Ball, WallTime::from_secs(now)) as f32,
            sound_age: self.fresh.age_or_inf(Feed::Sound, WallTime::from_secs(now)) as f32,
        });
    }

    fn on_odom(&mut self, m: &nav_msgs::Odometry) {
        let p = &m.pose.pose;
        let o = OdomReading { x: p.position.x, y: p.position.y, theta: yaw(&p.orientation), t: stamp_of(&m.header) };
        self.feed(Input::Odom(o));
    }

    fn on_joints(&mut self, m: &sensor_msgs::JointState) {
        match m.position[..] {
            [_, lift, yaw, pitch] => {
                self.feed(Input::Joints(JointReading { lift, yaw, pitch, t: stamp_of(&m.header) }))
            }
            _ => self.refused.refuse(format_args!("kinematic_joints: {} positions, expected 4", m.position.len())),
        }
    }

    fn on_cliff(&mut self, m: &std_msgs::Float32MultiArray) {
        match m.data[..] {
            [left, right] => self.feed(Input::Cliff(CliffReading { left, right, t: rosrust::now().seconds() })),
            // Refused and not fresh: a cliff stream of garbage goes stale and stops the wheels.
            _ => self.refused.refuse(format_args!("cliff: {} values, expected 2", m.data.len())),
        }
    }

    fn on_sonar(&mut self, m: &sensor_msgs::Range) {
        self.feed(Input::Sonar(SonarReading { range: m.range, t: stamp_of(&m.header) }));
    }

    fn camera(&mut self, what: &str, name: &str) -> Option<Camera> {
        let c = name.parse::<Camera>().ok();
        if c.is_none() {
            self.refused.refuse(format_args!("{what} from camera {name:?} (expected left or right)"));
        }
        c
    }

    fn on_ball(&mut self, m: &miro_rl_msgs::Ball) {
        let Some(camera) = self.camera("ball", &m.camera) else { return };
        if !m.seen {
            self.seen(Feed::Ball);
            return;
        }
        let range = f64::from(m.range);
        let ball = BallPercept {
            camera,
            bearing: m.bearing.into(),
            elevation: m.elevation.into(),
            range_m: (range.is_finite() && range > 0.0).then_some(range),
            t: stamp_of(&m.header),
        };
        if ball.check().is_ok() {
            self.seen(Feed::Ball);
        }
        self.feed(Input::Ball(ball));
    }

    fn on_faces(&mut self, m: &miro_rl_msgs::Faces) {
        let Some(camera) = self.camera("faces", &m.camera) else { return };
        if m.faces.is_empty() {
            self.seen(Feed::Faces);
            return;
        }
        if m.width == 0 {
            self.refused.refuse("faces with a frame width of 0");
            return;
        }
        self.seen(Feed::Faces);
        let t = stamp_of(&m.header);
        for f in &m.faces {
            let id = if f.id.is_empty() { format!("track{}", f.track) } else { f.id.clone() };
            self.feed(Input::Face(FacePercept {
                camera,
                bearing: f.bearing.into(),
                elevation: f.elevation.into(),
                size: (f64::from(f.bbox[2]) / f64::from(m.width)).clamp(0.0, 1.0),
                id,
                t,
            }));
        }
    }

    fn on_sound(&mut self, m: &miro_rl_msgs::Sound) {
        let sound = SoundPercept { azimuth: m.azimuth.into(), confidence: m.confidence.into(), t: stamp_of(&m.header) };
        if sound.check().is_ok() {
            self.seen(Feed::Sound);
        }
        self.feed(Input::Sound(sound));
    }

    /// A valid message of `feed` arrived now (its age on BehaviourStatus).
    fn seen(&mut self, feed: Feed) {
        self.fresh.seen(feed, self.clock.wall(), &mut Vec::new());
    }

    fn on_decision(&mut self, action: &str) {
        match EnergyAction::parse_text(action) {
            Ok(a) => {
                self.seen(Feed::EnergyDecision);
                self.go_to_dock = a == EnergyAction::GoToDock;
                self.frame(self.clock.now(), false);
            }
            Err(e) => self.refused.refuse(format_args!("energy decision: {e}")),
        }
    }

    fn on_action(&mut self, m: &miro_rl_msgs::EngagementAction) {
        match EngageAction::parse_text(&m.action) {
            Ok(a) => {
                self.seen(Feed::EngagementAction);
                let now = self.clock.now();
                self.action = Some((m.seq, a, now));
                self.frame(now, false);
            }
            Err(e) => self.refused.refuse(format_args!("engagement action: {e}")),
        }
    }

    /// The control tick: ends body contacts whose release has lasted, then one frame.
    fn tick(&mut self, report: bool, status: bool) {
        let now = self.clock.now();
        let ended = self.touch.poll(now);
        self.publish_touch(Ok(ended));
        self.frame(now, report);
        if status {
            self.publish_status(StatusEvent::Status, now);
        }
    }

    /// What the robot should be doing now.
    fn choose(&self, now: f64) -> Behaviour {
        if self.go_to_dock {
            return if self.ctl.at_dock() { Behaviour::Docked } else { Behaviour::GoToDock };
        }
        match self.action {
            Some((_, a, since)) if now - since <= self.action_timeout => match a {
                EngageAction::TrackBall => Behaviour::TrackBall,
                EngageAction::RespondToSound => Behaviour::RespondToSound,
                EngageAction::DetectFace => Behaviour::DetectFace,
            },
            _ => Behaviour::Play,
        }
    }

    /// One control frame: picks the behaviour, (re)starts it in the controller when it changed
    /// or a new action came, sends the controller's (safe) frame, and reports the motion state
    /// when it changed or `report` asks. Runs on the control tick, and at once when a new
    /// decision or action arrives, so the robot starts an action without waiting for the tick.
    fn frame(&mut self, now: f64, report: bool) {
        let behaviour = self.choose(now);
        // A new action restarts its behaviour even when it is the same one again.
        let new_action = self.action.is_some_and(|(_, _, since)| since > self.behaviour_since);
        let changed = behaviour != self.ctl.behaviour() || (new_action && is_engagement(behaviour));
        if changed {
            self.behaviour_since = now;
            self.report.last_outcome.clear();
            self.report.last_success = false;
            self.feed_at(Input::SetBehaviour(behaviour), now);
        }
        self.feed_at(Input::Tick, now);
        let frame = self.ctl.control(now);
        self.control.send(&frame);
        if changed || report || self.motion_changed {
            self.motion_changed = false;
            self.motion_pub.send(self.motion_state());
        }
    }

    fn motion_state(&self) -> miro_rl_msgs::MotionState {
        let behaviour = self.ctl.behaviour();
        miro_rl_msgs::MotionState {
            header: std_msgs::Header { stamp: rosrust::now(), ..Default::default() },
            behaviour: behaviour.label().into(),
            energy_mode: behaviour.energy_mode().label().into(),
            engagement_state: self.ctl.motion().label().into(),
            action_seq: match self.action {
                Some((seq, _, _)) if is_engagement(behaviour) => seq,
                _ => 0,
            },
            at_dock: self.ctl.at_dock(),
        }
    }
}

/// Polls the ROS master every `period` seconds (0: never) and hands each answer or silence to
/// the controller, whose safety stops the wheels while the master is gone (`master_timeout`).
/// ROS 1 is peer to peer: without a master our frames may still reach the robot, but nothing
/// of the suite can re-register until it is back, so the robot should not drive meanwhile.
fn watch_master(bridge: &Shared<Bridge>, period: f64) {
    if period.is_nan() || period <= 0.0 {
        return;
    }
    let (b, master) = (bridge.clone(), rosrust::api::resolve::master());
    let caller = rosrust::name();
    let period = std::time::Duration::from_secs_f64(period.min(10.0));
    std::thread::spawn(move || {
        while rosrust::is_ok() {
            let answered = xmlrpc::ros_call(&master, "getPid", &[caller.as_str().into()], period).is_ok();
            b.lock().feed(Input::Master(answered));
            std::thread::sleep(period);
        }
    });
}

/// What the bridge keeps the age of (none of them stops anything: the sensor streams' staleness
/// is `Safety`'s).
fn ages_only() -> Thresholds<Feed> {
    let feeds = [Feed::EnergyDecision, Feed::EngagementAction, Feed::Faces, Feed::Ball, Feed::Sound];
    Thresholds(feeds.into_iter().map(|f| (f, None)).collect())
}

fn is_engagement(b: Behaviour) -> bool {
    matches!(b, Behaviour::TrackBall | Behaviour::RespondToSound | Behaviour::DetectFace)
}

fn yaw(q: &geometry_msgs::Quaternion) -> f64 {
    (2.0 * (q.w * q.z + q.x * q.y)).atan2(1.0 - 2.0 * (q.y * q.y + q.z * q.z))
}

fn start() -> Result<(), StartError> {
    let robot = common::robot_name()?;
    let touch_cfg: TouchConfig = common::config_section("~touch", "touch")?;
    let dock: DockConfig = common::config_section("~dock", "dock")?;
    common::moved("~controller/dock", "~dock")?;
    let mut cfg: ControllerConfig = common::config_section("~controller", "controller")?;
    cfg.dock = dock;
    let ctl = Controller::new(cfg).map_err(|e| common::NodeError::Config {
        file: None,
        name: common::resolved("~controller"),
        source: e.into(),
    })?;
    let control_rate: f64 = param("~control_rate", 50.0)?;
    let motion_rate: f64 = param("~motion_rate", 10.0)?;
    let status_rate: f64 = param("~status_rate", 1.0)?;
    let action_timeout: f64 = param("~action_timeout", 8.0)?;
    let bridge = Shared::new(Bridge {
        clock: Clock::start(),
        touch: TouchDecoder::new(touch_cfg),
        ctl,
        events: Vec::new(),
        go_to_dock: false,
        action: None,
        action_timeout,
        behaviour_since: 0.0,
        report: Report::default(),
        motion_changed: false,
        refused: Refusals::default(),
        fresh: Freshness::new(WallTime::from_secs(0.0), &ages_only())?,
        voltage_pub: Topic::new("battery_voltage", 10)?,
        touch_pub: Topic::new("touch", 50)?,
        motion_pub: Topic::new("motion_state", 10)?,
        status_pub: Topic::new("behaviour/status", 50)?,
        control: Control::new(&robot)?,
    });
    let sensor = |t: &str| format!("/{robot}/sensors/{t}");
    let b = bridge.clone();
    let _battery =
        rosrust::subscribe(&sensor("battery"), 10, move |m: miro2_msg::BatteryState| b.lock().on_battery(m.voltage))?;
    let b = bridge.clone();
    let _head =
        rosrust::subscribe(&sensor("touch_head"), 50, move |m: std_msgs::UInt16| b.lock().on_touch(true, m.data))?;
    let b = bridge.clone();
    let _body =
        rosrust::subscribe(&sensor("touch_body"), 50, move |m: std_msgs::UInt16| b.lock().on_touch(false, m.data))?;
    let b = bridge.clone();
    let _odom = rosrust::subscribe(&sensor("odom"), 5, move |m: nav_msgs::Odometry| b.lock().on_odom(&m))?;
    let b = bridge.clone();
    let _joints =
        rosrust::subscribe(&sensor("kinematic_joints"), 5, move |m: sensor_msgs::JointState| b.lock().on_joints(&m))?;
    let b = bridge.clone();
    let _cliff = rosrust::subscribe(&sensor("cliff"), 5, move |m: std_msgs::Float32MultiArray| b.lock().on_cliff(&m))?;
    let b = bridge.clone();
    let _sonar = rosrust::subscribe(&sensor("sonar"), 5, move |m: sensor_msgs::Range| b.lock().on_sonar(&m))?;
    let b = bridge.clone();
    let _ball = rosrust::subscribe("ball", 10, move |m: miro_rl_msgs::Ball| b.lock().on_ball(&m))?;
    let b = bridge.clone();
    let _faces = rosrust::subscribe("faces", 10, move |m: miro_rl_msgs::Faces| b.lock().on_faces(&m))?;
    let b = bridge.clone();
    let _sound = rosrust::subscribe("sound", 10, move |m: miro_rl_msgs::Sound| b.lock().on_sound(&m))?;
    let b = bridge.clone();
    let _decision = rosrust::subscribe("energy/decision", 10, move |m: miro_rl_msgs::EnergyDecision| {
        b.lock().on_decision(&m.action)
    })?;
    let b = bridge.clone();
    let _action =
        rosrust::subscribe("engagement/action", 10, move |m: miro_rl_msgs::EngagementAction| b.lock().on_action(&m))?;
    watch_master(&bridge, param("~master_period", 0.5)?);
    ros_info!("bridging /{robot}: closed-loop control at {control_rate} Hz");

    let mut rate = common::WallRate::new(control_rate.clamp(1.0, 100.0));
    let every = |hz: f64| (control_rate / hz.clamp(0.01, control_rate)).round().max(1.0) as u64;
    let (motion_every, status_every) = (every(motion_rate), every(status_rate));
    let mut tick = 0u64;
    while rosrust::is_ok() {
        rate.sleep();
        tick += 1;
        bridge.lock().tick(tick % motion_every == 0, tick % status_every == 0);
    }
    // Leave the robot standing still.
    let mut stop = geometry_msgs::TwistStamped::default();
    stop.header.stamp = rosrust::now();
    bridge.lock().control.cmd_vel.send(stop);
    Ok(())
}

fn main() {
    common::run("miro_bridge", start);
}
