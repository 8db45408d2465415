//! The closed-loop behaviours, sans-IO: percepts and sensor readings in, control frames and
//! events out.
//!
//! The caller (the bridge, the mock, a test) feeds [`Input`]s with the time they arrived
//! ([`Controller::handle`], which also runs the behaviours' state machines), asks for a frame on
//! its control tick ([`Controller::control`]), and calls `handle(Input::Tick, ..)` no later than
//! [`Controller::deadline`]. Every frame passes through [`Safety::apply`] last.
//!
//! Targets are kept in the odometry ("world") frame: a ball, face or sound direction seen
//! while the robot turns stays where it was, and the head and body turn towards it from
//! wherever they are. Without odometry the world frame is the body frame (and the safety layer
//! keeps the wheels still anyway).
//!
//! The motion state published to the learners ([`Activity::motion`]) is what the robot is
//! actually doing: `tracking_ball` only while a ball percept is fresh, `responding_to_sound`
//! while turning to or facing a heard sound, `detecting_face` only while a face is held;
//! searching, scanning, listening, play and the dock are `inactive`.

use std::collections::VecDeque;

use miro_rl_core::config::{check_range, join, ConfigError, Validate};
use miro_rl_core::engagement::MotionState;
use serde::{Deserialize, Serialize};
use strum::{EnumIter, EnumString, IntoStaticStr};

use crate::behaviour::{Behaviour, Command, DockConfig, Pose};
use crate::limits::{illum_word, COSMETIC_DEFAULT, JOINT_DEFAULT, JOINT_MAX, JOINT_MIN};
use crate::percept::{
    body_bearing, wrap, BadInput, BallPercept, Camera, CliffReading, FacePercept, JointReading, OdomReading,
    SonarReading, SoundPercept,
};
use crate::safety::{Safety, SafetyConfig, SafetyEvent};

/// Readings kept for placing percepts in time (about a second at 50 Hz).
const HISTORY: usize = 64;

/// Appends a reading in stamp order; a stamp going backwards (a clock reset) starts afresh.
fn remember<T>(h: &mut VecDeque<T>, r: T, t: f64, stamp: impl Fn(&T) -> f64) {
    match h.back().map(&stamp) {
        Some(last) if t == last => {
            h.pop_back();
        }
        Some(last) if t < last => h.clear(),
        _ => {}
    }
    if h.len() == HISTORY {
        h.pop_front();
    }
    h.push_back(r);
}

/// The two readings either side of stamp `t` and how far between them `t` is (0..1). A stamp
/// within 50 ms after the newest reading uses the newest; outside the history: `None`.
fn bracket<T>(h: &VecDeque<T>, t: f64, stamp: impl Fn(&T) -> f64) -> Option<(&T, &T, f64)> {
    let last = h.back()?;
    if t >= stamp(last) {
        return (t - stamp(last) <= 0.05).then_some((last, last, 0.0));
    }
    let i = h.iter().rposition(|r| stamp(r) <= t)?;
    let (a, b) = (&h[i], &h[i + 1]);
    let span = stamp(b) - stamp(a);
    let f = if span > 0.0 { ((t - stamp(a)) / span).clamp(0.0, 1.0) } else { 0.0 };
    Some((a, b, f))
}

/// One frame for MiRo-E's control topics, inside the limits.
pub type ControlFrame = Command;

const DEG: f64 = std::f64::consts::PI / 180.0;
const YAW: usize = 2;

/// Head and body motion shared by the behaviours. Key `head`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HeadConfig {
    /// Head yaw sweep while scanning, radians either side. Default 0.8 (46 degrees).
    pub scan_amplitude: f64,
    /// Seconds for one sweep left and right. Default 4.
    pub scan_period: f64,
    /// Body turn rate per radian of bearing error, 1/s. Default 2.5.
    pub turn_gain: f64,
    /// Body turn rate limit, rad/s. Default 1.5.
    pub max_turn: f64,
    /// No body turn for bearing errors below this, radians. Default 0.035 (2 degrees).
    pub turn_deadband: f64,
    /// Turn rate while searching in place, rad/s. Default 0.8.
    pub search_turn: f64,
    /// A search for a lost ball or face first scans with the head for this long, seconds, then
    /// turns the body too, towards the side it was last seen on (a search for one never seen
    /// scans for one `scan_period` first). Default 1.5.
    pub scan_before_turn: f64,
    /// How far ahead of the wheel axis the cameras are, metres (ranges are from there).
    /// Default 0.1 (an estimate; the head sits over the front of the body).
    pub camera_offset: f64,
    /// A sensed joint position younger than this, seconds, is trusted over the last command.
    /// Default 0.2.
    pub joints_fresh: f64,
}

impl Default for HeadConfig {
    fn default() -> Self {
        HeadConfig {
            scan_amplitude: 0.8,
            scan_period: 4.0,
            turn_gain: 2.5,
            max_turn: 1.5,
            turn_deadband: 2.0 * DEG,
            search_turn: 0.8,
            scan_before_turn: 1.5,
            camera_offset: 0.1,
            joints_fresh: 0.2,
        }
    }
}

/// Track ball. Key `ball`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BallConfig {
    /// Stop this far from the ball (camera range), metres. Default 0.2.
    pub approach_distance: f64,
    /// No approach or retreat within this of the distance, metres. Default 0.015.
    pub distance_deadband: f64,
    /// Approach speed per metre of distance error, 1/s (slows near the ball). Default 1.0.
    pub speed_gain: f64,
    /// Approach speed limit, m/s (the MDK demo approaches at 0.2). Default 0.2.
    pub max_speed: f64,
    /// No forward motion while the ball is more than this off the body axis, radians. Default 0.35.
    pub approach_cone: f64,
    /// The ball counts as lost after this long without a percept, seconds. Default 1.0.
    pub lost_after: f64,
    /// A search that has not found the ball after this long, seconds, reports it lost (and
    /// goes on searching). Default 8.
    pub report_lost_after: f64,
    /// Reached: within this of the distance, metres, ... Default 0.04.
    pub reached_tolerance: f64,
    /// ... and within this of straight ahead, radians ... Default 0.07 (4 degrees).
    pub centred_tolerance: f64,
    /// ... for this long, seconds. Default 0.5.
    pub settle: f64,
    /// Head pose while looking for the ball on the floor: lift (larger is lower) and pitch
    /// (+ nose down), radians. Defaults 50 and 8 degrees.
    pub lift: f64,
    pub pitch: f64,
}

impl Default for BallConfig {
    fn default() -> Self {
        BallConfig {
            approach_distance: 0.2,
            distance_deadband: 0.015,
            speed_gain: 1.0,
            max_speed: 0.2,
            approach_cone: 0.35,
            lost_after: 1.0,
            report_lost_after: 8.0,
            reached_tolerance: 0.04,
            centred_tolerance: 4.0 * DEG,
            settle: 0.5,
            lift: 50.0 * DEG,
            pitch: 8.0 * DEG,
        }
    }
}

/// Respond to sound. Key `sound`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SoundConfig {
    /// Events below this confidence are ignored. Default 0.3.
    pub min_confidence: f64,
    /// A sound heard up to this long before the behaviour starts is still turned to, seconds.
    /// Default 5.
    pub memory: f64,
    /// Facing: body within this of the sound's direction, radians ... Default 0.087 (5 degrees).
    pub facing_tolerance: f64,
    /// ... for this long, seconds. Default 0.3.
    pub settle: f64,
    /// Ear position while listening (0..1, 0.3333 neutral). Default 0.8.
    pub ears: f64,
}

impl Default for SoundConfig {
    fn default() -> Self {
        SoundConfig { min_confidence: 0.3, memory: 5.0, facing_tolerance: 5.0 * DEG, settle: 0.3, ears: 0.8 }
    }
}

/// Detect face. Key `face`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FaceConfig {
    /// Head pose at face height: lift and pitch, radians. Defaults 15 and -15 degrees.
    pub lift: f64,
    pub pitch: f64,
    /// The body turns once the head would have to turn further than this, radians. Default 0.5.
    pub body_threshold: f64,
    /// The face counts as lost after this long without a percept, seconds. Default 1.0.
    pub lost_after: f64,
    /// A search that has not found a face after this long reports it lost, seconds. Default 4.
    pub report_lost_after: f64,
    /// Held: within this of the head's axis, radians ... Default 0.087 (5 degrees).
    pub centred_tolerance: f64,
    /// ... for this long, seconds. Default 1.
    pub hold_time: f64,
    /// A blink every this many seconds, lasting `blink_time`. Defaults 4 and 0.2.
    pub blink_period: f64,
    pub blink_time: f64,
}

impl Default for FaceConfig {
    fn default() -> Self {
        FaceConfig {
            lift: 15.0 * DEG,
            pitch: -15.0 * DEG,
            body_threshold: 0.5,
            lost_after: 1.0,
            report_lost_after: 4.0,
            centred_tolerance: 5.0 * DEG,
            hold_time: 1.0,
            blink_period: 4.0,
            blink_time: 0.2,
        }
    }
}

/// Getting round an obstacle on the way to the dock. Key `avoid`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AvoidConfig {
    /// Driving counts as blocked when the sonar sees something this close, metres (or a cliff
    /// sensor sees no floor). Default 0.15.
    pub block_range: f64,
    /// Back off at this speed, m/s, for `back_time` seconds. Defaults 0.1 and 1.0.
    pub back_speed: f64,
    pub back_time: f64,
    /// Then turn in place by this much, radians. Default 1.05 (60 degrees).
    pub turn_angle: f64,
    /// Then drive this far on the new heading, metres, at `skirt_speed`. Defaults 0.35 and 0.15.
    pub skirt_distance: f64,
    pub skirt_speed: f64,
    /// Turn the other way after this many blocks in a row on one side. Default 3.
    pub switch_side_after: u32,
    /// After this many blocks without reaching the dock, report failure (and go on trying).
    /// Default 8.
    pub max_retries: u32,
    /// What the sonar sees within this range, metres (and where a cliff sensor lost the floor),
    /// is remembered on odometry while going to the dock. Default 0.5.
    pub map_range: f64,
    /// The way to the dock keeps the body's centre this far from remembered points, metres.
    /// Default 0.3.
    pub clearance: f64,
}

impl Default for AvoidConfig {
    fn default() -> Self {
        AvoidConfig {
            block_range: 0.15,
            back_speed: 0.1,
            back_time: 1.0,
            turn_angle: 60.0 * DEG,
            skirt_distance: 0.35,
            skirt_speed: 0.15,
            switch_side_after: 3,
            max_retries: 8,
            map_range: 0.5,
            clearance: 0.3,
        }
    }
}

/// Everything the controller is configured with.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControllerConfig {
    pub safety: SafetyConfig,
    pub head: HeadConfig,
    pub ball: BallConfig,
    pub sound: SoundConfig,
    pub face: FaceConfig,
    pub dock: DockConfig,
    pub avoid: AvoidConfig,
}

fn pos(p: &str, k: &str, v: f64, hi: f64) -> Result<(), ConfigError> {
    check_range(p, k, v, 0.0, hi, true)
}

impl Validate for HeadConfig {
    fn validate(&self, p: &str) -> Result<(), ConfigError> {
        check_range(p, "scan_amplitude", self.scan_amplitude, 0.0, JOINT_MAX[YAW], false)?;
        pos(p, "scan_period", self.scan_period, 600.0)?;
        pos(p, "turn_gain", self.turn_gain, 20.0)?;
        pos(p, "max_turn", self.max_turn, crate::limits::MAX_ANGULAR)?;
        check_range(p, "turn_deadband", self.turn_deadband, 0.0, 0.5, false)?;
        pos(p, "search_turn", self.search_turn, crate::limits::MAX_ANGULAR)?;
        check_range(p, "scan_before_turn", self.scan_before_turn, 0.0, 600.0, false)?;
        check_range(p, "camera_offset", self.camera_offset, 0.0, 0.5, false)?;
        pos(p, "joints_fresh", self.joints_fresh, 10.0)
    }
}

impl Validate for BallConfig {
    fn validate(&self, p: &str) -> Result<(), ConfigError> {
        pos(p, "approach_distance", self.approach_distance, 5.0)?;
        check_range(p, "distance_deadband", self.distance_deadband, 0.0, 1.0, false)?;
        pos(p, "speed_gain", self.speed_gain, 20.0)?;
        pos(p, "max_speed", self.max_speed, crate::limits::MAX_LINEAR)?;
        pos(p, "approach_cone", self.approach_cone, std::f64::consts::PI)?;
        pos(p, "lost_after", self.lost_after, 60.0)?;
        pos(p, "report_lost_after", self.report_lost_after, 3600.0)?;
        pos(p, "reached_tolerance", self.reached_tolerance, 1.0)?;
        pos(p, "centred_tolerance", self.centred_tolerance, 1.0)?;
        check_range(p, "settle", self.settle, 0.0, 60.0, false)?;
        check_range(p, "lift", self.lift, JOINT_MIN[1], JOINT_MAX[1], false)?;
        check_range(p, "pitch", self.pitch, JOINT_MIN[3], JOINT_MAX[3], false)
    }
}

impl Validate for SoundConfig {
    fn validate(&self, p: &str) -> Result<(), ConfigError> {
        check_range(p, "min_confidence", self.min_confidence, 0.0, 1.0, false)?;
        check_range(p, "memory", self.memory, 0.0, 3600.0, false)?;
        pos(p, "facing_tolerance", self.facing_tolerance, 1.0)?;
        check_range(p, "settle", self.settle, 0.0, 60.0, false)?;
        check_range(p, "ears", self.ears, 0.0, 1.0, false)
    }
}

impl Validate for FaceConfig {
    fn validate(&self, p: &str) -> Result<(), ConfigError> {
        check_range(p, "lift", self.lift, JOINT_MIN[1], JOINT_MAX[1], false)?;
        check_range(p, "pitch", self.pitch, JOINT_MIN[3], JOINT_MAX[3], false)?;
        check_range(p, "body_threshold", self.body_threshold, 0.0, JOINT_MAX[YAW], false)?;
        pos(p, "lost_after", self.lost_after, 60.0)?;
        pos(p, "report_lost_after", self.report_lost_after, 3600.0)?;
        pos(p, "centred_tolerance", self.centred_tolerance, 1.0)?;
        check_range(p, "hold_time", self.hold_time, 0.0, 60.0, false)?;
        pos(p, "blink_period", self.blink_period, 600.0)?;
        check_range(p, "blink_time", self.blink_time, 0.0, self.blink_period, false)
    }
}

impl Validate for AvoidConfig {
    fn validate(&self, p: &str) -> Result<(), ConfigError> {
        pos(p, "block_range", self.block_range, 1.0)?;
        pos(p, "back_speed", self.back_speed, crate::limits::MAX_LINEAR)?;
        check_range(p, "back_time", self.back_time, 0.0, 30.0, false)?;
        pos(p, "turn_angle", self.turn_angle, std::f64::consts::PI)?;
        check_range(p, "skirt_distance", self.skirt_distance, 0.0, 10.0, false)?;
        pos(p, "skirt_speed", self.skirt_speed, crate::limits::MAX_LINEAR)?;
        check_range(p, "switch_side_after", f64::from(self.switch_side_after), 1.0, 1000.0, false)?;
        check_range(p, "max_retries", f64::from(self.max_retries), 1.0, 1e6, false)?;
        check_range(p, "map_range", self.map_range, 0.0, crate::percept::SONAR_MAX, false)?;
        check_range(p, "clearance", self.clearance, 0.0, 5.0, false)
    }
}

impl Validate for ControllerConfig {
    fn validate(&self, p: &str) -> Result<(), ConfigError> {
        self.safety.validate(&join(p, "safety"))?;
        self.head.validate(&join(p, "head"))?;
        self.ball.validate(&join(p, "ball"))?;
        self.sound.validate(&join(p, "sound"))?;
        self.face.validate(&join(p, "face"))?;
        let d = join(p, "dock");
        check_range(&d, "x", self.dock.x, -1e6, 1e6, false)?;
        check_range(&d, "y", self.dock.y, -1e6, 1e6, false)?;
        pos(&d, "radius", self.dock.radius, 100.0)?;
        pos(&d, "speed", self.dock.speed, crate::limits::MAX_LINEAR)?;
        self.avoid.validate(&join(p, "avoid"))?;
        if self.avoid.block_range < self.safety.sonar_stop {
            return Err(ConfigError::new(
                join(&join(p, "avoid"), "block_range"),
                format!(
                    "{} is inside safety.sonar_stop {}: driving would stop before it counts as blocked",
                    self.avoid.block_range, self.safety.sonar_stop
                ),
            ));
        }
        Ok(())
    }
}

/// What the controller is told.
#[derive(Debug, Clone, PartialEq)]
pub enum Input {
    /// Start (or restart) a behaviour.
    SetBehaviour(Behaviour),
    Ball(BallPercept),
    Face(FacePercept),
    Sound(SoundPercept),
    Odom(OdomReading),
    Joints(JointReading),
    Cliff(CliffReading),
    Sonar(SonarReading),
    /// One poll of the ROS master: whether it answered ([`crate::safety::Safety::master`]).
    Master(bool),
    /// Nothing arrived; time passed.
    Tick,
}

/// What the robot is actually doing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, IntoStaticStr, EnumString, EnumIter)]
#[serde(rename_all = "snake_case")]
#[strum(serialize_all = "snake_case")]
pub enum Activity {
    Idle,
    Playing,
    /// Track ball, no ball in sight: scanning with the head, then turning.
    SearchingBall,
    /// A ball is in sight and being centred, approached or followed.
    TrackingBall,
    /// Respond to sound, nothing heard yet.
    Listening,
    OrientingToSound,
    FacingSound,
    /// Detect face, no face in sight.
    ScanningForFace,
    HoldingFace,
    GoingToDock,
    /// Backing off, turning or skirting round something on the way to the dock.
    AvoidingObstacle,
    Docked,
}

impl Activity {
    pub fn label(self) -> &'static str {
        self.into()
    }

    /// The learners' motion state for this activity (see the module docs for the rule).
    pub fn motion(self) -> MotionState {
        match self {
            Activity::TrackingBall => MotionState::TrackingBall,
            Activity::OrientingToSound | Activity::FacingSound => MotionState::RespondingToSound,
            Activity::HoldingFace => MotionState::DetectingFace,
            _ => MotionState::Inactive,
        }
    }
}

/// A behaviour did what it is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, IntoStaticStr, EnumString, EnumIter)]
#[serde(rename_all = "snake_case")]
#[strum(serialize_all = "snake_case")]
pub enum Success {
    /// Centred and at the approach distance.
    BallReached,
    /// The body faces the last sound.
    FacedSound,
    /// A face held centred for the hold time.
    FaceHeld,
    DockReached,
}

/// A behaviour could not do what it is for (it goes on trying).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, IntoStaticStr, EnumString, EnumIter)]
#[serde(rename_all = "snake_case")]
#[strum(serialize_all = "snake_case")]
pub enum Failure {
    /// No ball seen since the behaviour started, for `report_lost_after`.
    BallNotFound,
    /// The ball was seen, then not for `lost_after + report_lost_after`.
    BallLost,
    FaceNotFound,
    FaceLost,
    /// `max_retries` blocks on the way to the dock.
    DockBlocked,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum OutcomeResult {
    Success(Success),
    Failure(Failure),
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Outcome {
    pub behaviour: Behaviour,
    pub result: OutcomeResult,
}

impl Outcome {
    pub fn is_success(&self) -> bool {
        matches!(self.result, OutcomeResult::Success(_))
    }

    /// `ball_reached`, `ball_lost`, ...
    pub fn label(&self) -> &'static str {
        match self.result {
            OutcomeResult::Success(s) => s.into(),
            OutcomeResult::Failure(f) => f.into(),
        }
    }
}

/// What the controller answers.
#[derive(Debug, Clone, PartialEq)]
pub enum Event {
    /// What the robot is doing changed (or a behaviour started).
    Activity {
        behaviour: Behaviour,
        activity: Activity,
        motion: MotionState,
    },
    Outcome(Outcome),
    Safety(SafetyEvent),
    /// A percept or reading was refused; nothing else changed.
    Rejected(BadInput),
}

/// A target in the odometry frame.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Target {
    Point { x: f64, y: f64 },
    Direction(f64),
}

#[derive(Debug, Clone, PartialEq)]
struct Seen {
    target: Target,
    /// Arrival time.
    at: f64,
    id: String,
    size: f64,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum DockPhase {
    Drive,
    Back { until: f64 },
    Turn { target: f64, until: f64 },
    Skirt { x: f64, y: f64, until: f64 },
}

/// The state of the behaviour under way (reset when one starts).
#[derive(Debug, Clone, PartialEq)]
struct Run {
    since: f64,
    /// Whether the target (ball or face) is in sight, as last advanced.
    in_sight: bool,
    ever_seen: bool,
    /// When the current scan or search began.
    search_since: f64,
    /// The side (+1 left, -1 right) the target was last seen on.
    side: f64,
    settled_since: Option<f64>,
    succeeded: bool,
    failed: bool,
    dock: DockPhase,
    retries: u32,
    blocks_on_side: u32,
    avoid_side: f64,
    /// Obstacle and cliff points seen on the way to the dock (odometry frame).
    obstacles: Vec<(f64, f64)>,
}

impl Run {
    fn new(now: f64) -> Self {
        Run {
            since: now,
            in_sight: false,
            ever_seen: false,
            search_since: now,
            side: 1.0,
            settled_since: None,
            succeeded: false,
            failed: false,
            dock: DockPhase::Drive,
            retries: 0,
            blocks_on_side: 0,
            avoid_side: 1.0,
            obstacles: Vec::new(),
        }
    }
}

/// The closed-loop controller: one behaviour at a time, safety applied last.
#[derive(Debug, Clone)]
pub struct Controller {
    cfg: ControllerConfig,
    safety: Safety,
    behaviour: Behaviour,
    run: Run,
    pose: Option<OdomReading>,
    joints: Option<(JointReading, f64)>,
    /// Recent odometry and joint readings by their own stamps, to place a percept where the
    /// robot and its head were when the image or sound was taken.
    odom_history: VecDeque<OdomReading>,
    joint_history: VecDeque<JointReading>,
    commanded: [f64; 4],
    ball: Option<Seen>,
    face: Option<Seen>,
    /// The last sound's direction in the world frame, when it arrived, and whether it is newer
    /// than the behaviour's start (or within `memory` before it).
    sound: Option<(f64, f64)>,
    activity: Activity,
    reported: Option<(Behaviour, Activity)>,
}

impl Controller {
    /// A controller standing idle. The config is validated (key prefix `controller`).
    pub fn new(cfg: ControllerConfig) -> Result<Self, ConfigError> {
        cfg.validate("controller")?;
        Ok(Controller {
            safety: Safety::new(cfg.safety.clone()),
            cfg,
            behaviour: Behaviour::Idle,
            run: Run::new(0.0),
            pose: None,
            joints: None,
            odom_history: VecDeque::with_capacity(HISTORY),
            joint_history: VecDeque::with_capacity(HISTORY),
            commanded: JOINT_DEFAULT,
            ball: None,
            face: None,
            sound: None,
            activity: Activity::Idle,
            reported: None,
        })
    }

    pub fn config(&self) -> &ControllerConfig {
        &self.cfg
    }

    pub fn behaviour(&self) -> Behaviour {
        self.behaviour
    }

    pub fn activity(&self) -> Activity {
        self.activity
    }

    pub fn motion(&self) -> MotionState {
        self.activity.motion()
    }

    pub fn safety(&self) -> &Safety {
        &self.safety
    }

    /// The odometry pose, if any arrived.
    pub fn pose(&self) -> Option<Pose> {
        self.pose.map(|o| Pose { x: o.x, y: o.y, theta: o.theta })
    }

    /// True at the dock (on odometry).
    pub fn at_dock(&self) -> bool {
        self.pose().is_some_and(|p| self.cfg.dock.distance(&p) <= self.cfg.dock.radius)
    }

    /// Handles one input that arrived at `now`, then advances the behaviour.
    pub fn handle(&mut self, input: Input, now: f64, out: &mut Vec<Event>) {
        let r = match input {
            Input::SetBehaviour(b) => {
                self.behaviour = b;
                self.run = Run::new(now);
                self.reported = None;
                Ok(())
            }
            Input::Ball(p) => p.check().map(|_| self.see_ball(&p, now)),
            Input::Face(p) => p.check().map(|_| self.see_face(&p, now)),
            Input::Sound(p) => p.check().map(|_| self.hear(&p, now)),
            Input::Odom(o) => o.check().map(|_| {
                self.pose = Some(o);
                remember(&mut self.odom_history, o, o.t, |r| r.t);
                self.safety.odometry(now);
            }),
            Input::Joints(j) => j.check().map(|_| {
                self.joints = Some((j, now));
                remember(&mut self.joint_history, j, j.t, |r| r.t);
            }),
            Input::Cliff(c) => self.safety.cliff(c, now),
            Input::Sonar(s) => self.safety.sonar(s, now),
            Input::Master(answered) => {
                self.safety.master(answered, now);
                Ok(())
            }
            Input::Tick => Ok(()),
        };
        if let Err(e) = r {
            out.push(Event::Rejected(e));
        }
        self.advance(now, out);
    }

    /// The latest time by which `handle(Input::Tick, ..)` should be called.
    pub fn deadline(&self) -> Option<f64> {
        let mut d: Vec<f64> = self.safety.deadline().into_iter().collect();
        let r = &self.run;
        let (lost_after, report) = match self.behaviour {
            Behaviour::TrackBall => (self.cfg.ball.lost_after, self.cfg.ball.report_lost_after),
            Behaviour::DetectFace => (self.cfg.face.lost_after, self.cfg.face.report_lost_after),
            _ => (0.0, 0.0),
        };
        if let Some(s) = self.target() {
            if r.in_sight {
                d.push(s.at + lost_after);
            }
        }
        if matches!(self.behaviour, Behaviour::TrackBall | Behaviour::DetectFace) && !r.in_sight && !r.failed {
            d.push(r.search_since + report);
        }
        if let (Some(s), false) = (r.settled_since, r.succeeded) {
            let hold = match self.behaviour {
                Behaviour::TrackBall => self.cfg.ball.settle,
                Behaviour::RespondToSound => self.cfg.sound.settle,
                Behaviour::DetectFace => self.cfg.face.hold_time,
                _ => 0.0,
            };
            d.push(s + hold);
        }
        match r.dock {
            DockPhase::Drive => {}
            DockPhase::Back { until } | DockPhase::Turn { until, .. } | DockPhase::Skirt { until, .. } => d.push(until),
        }
        d.into_iter().reduce(f64::min)
    }

    fn theta(&self) -> f64 {
        self.pose.map_or(0.0, |p| p.theta)
    }

    fn xy(&self) -> (f64, f64) {
        self.pose.map_or((0.0, 0.0), |p| (p.x, p.y))
    }

    /// Where the cameras are, in the world frame.
    fn camera_point(&self) -> (f64, f64) {
        let (x, y) = self.xy();
        let th = self.theta();
        (x + self.cfg.head.camera_offset * th.cos(), y + self.cfg.head.camera_offset * th.sin())
    }

    /// The head's yaw now: sensed when fresh, else the last command.
    fn head_yaw(&self, now: f64) -> f64 {
        match self.joints {
            Some((j, at)) if now - at <= self.cfg.head.joints_fresh => j.yaw,
            _ => self.commanded[YAW],
        }
    }

    /// The odometry pose when the stamp `t` was taken, interpolated between readings; the
    /// latest pose when `t` is not covered by the recent readings (another clock, or too old).
    fn pose_at(&self, t: f64) -> (f64, f64, f64) {
        let latest = (self.xy().0, self.xy().1, self.theta());
        match bracket(&self.odom_history, t, |r| r.t) {
            Some((a, b, f)) => (a.x + (b.x - a.x) * f, a.y + (b.y - a.y) * f, a.theta + wrap(b.theta - a.theta) * f),
            None => latest,
        }
    }

    /// The head's yaw when the stamp `t` was taken (as [`Self::pose_at`]; the yaw now otherwise).
    fn yaw_at(&self, t: f64, now: f64) -> f64 {
        let fresh = self.joints.is_some_and(|(_, at)| now - at <= self.cfg.head.joints_fresh);
        match bracket(&self.joint_history, t, |r| r.t) {
            Some((a, b, f)) if fresh => a.yaw + (b.yaw - a.yaw) * f,
            _ => self.head_yaw(now),
        }
    }

    /// The world direction of a bearing seen at stamp `t`, and where the cameras were then.
    fn sighting(&self, camera: Camera, bearing: f64, t: f64, now: f64) -> (f64, (f64, f64)) {
        let (x, y, theta) = self.pose_at(t);
        let off = self.cfg.head.camera_offset;
        let phi = theta + body_bearing(camera, bearing, self.yaw_at(t, now));
        (phi, (x + off * theta.cos(), y + off * theta.sin()))
    }

    fn see_ball(&mut self, p: &BallPercept, now: f64) {
        let (phi, (cx, cy)) = self.sighting(p.camera, p.bearing, p.t, now);
        let target = match p.range_m {
            Some(r) => Target::Point { x: cx + r * phi.cos(), y: cy + r * phi.sin() },
            None => Target::Direction(wrap(phi)),
        };
        self.ball = Some(Seen { target, at: now, id: String::new(), size: 0.0 });
    }

    fn see_face(&mut self, p: &FacePercept, now: f64) {
        // Keep following the face we have unless it is gone or this one is bigger.
        if let Some(f) = &self.face {
            let fresh = now - f.at <= self.cfg.face.lost_after;
            if fresh && f.id != p.id && p.size < f.size {
                return;
            }
        }
        let (phi, _) = self.sighting(p.camera, p.bearing, p.t, now);
        self.face = Some(Seen { target: Target::Direction(wrap(phi)), at: now, id: p.id.clone(), size: p.size });
    }

    fn hear(&mut self, p: &SoundPercept, now: f64) {
        if p.confidence < self.cfg.sound.min_confidence {
            return;
        }
        let (_, _, theta) = self.pose_at(p.t);
        let phi = wrap(theta + p.azimuth + self.yaw_at(p.t, now));
        self.sound = Some((phi, now));
        if self.behaviour == Behaviour::RespondToSound {
            self.run.settled_since = None;
            self.run.succeeded = false;
        }
    }

    /// The sound the behaviour responds to, if any.
    fn sound_target(&self) -> Option<f64> {
        let (phi, at) = self.sound?;
        (at >= self.run.since - self.cfg.sound.memory).then_some(phi)
    }

    /// The ball or face the behaviour follows.
    fn target(&self) -> Option<&Seen> {
        match self.behaviour {
            Behaviour::TrackBall => self.ball.as_ref(),
            Behaviour::DetectFace => self.face.as_ref(),
            _ => None,
        }
    }

    /// Bearing (body frame) and range (from the cameras) of a target now.
    fn relative(&self, t: Target) -> (f64, Option<f64>) {
        match t {
            Target::Point { x, y } => {
                let (cx, cy) = self.camera_point();
                (wrap((y - cy).atan2(x - cx) - self.theta()), Some((x - cx).hypot(y - cy)))
            }
            Target::Direction(phi) => (wrap(phi - self.theta()), None),
        }
    }

    fn advance(&mut self, now: f64, out: &mut Vec<Event>) {
        let mut se = Vec::new();
        self.safety.update(now, &mut se);
        out.extend(se.into_iter().map(Event::Safety));
        match self.behaviour {
            Behaviour::TrackBall | Behaviour::DetectFace => self.advance_seek(now, out),
            Behaviour::RespondToSound => self.advance_sound(now, out),
            Behaviour::GoToDock => self.advance_dock(now, out),
            _ => {}
        }
        self.activity = self.current_activity();
        if self.reported != Some((self.behaviour, self.activity)) {
            self.reported = Some((self.behaviour, self.activity));
            out.push(Event::Activity {
                behaviour: self.behaviour,
                activity: self.activity,
                motion: self.activity.motion(),
            });
        }
    }

    fn current_activity(&self) -> Activity {
        match self.behaviour {
            Behaviour::Idle => Activity::Idle,
            Behaviour::Play => Activity::Playing,
            Behaviour::TrackBall if self.run.in_sight => Activity::TrackingBall,
            Behaviour::TrackBall => Activity::SearchingBall,
            Behaviour::DetectFace if self.run.in_sight => Activity::HoldingFace,
            Behaviour::DetectFace => Activity::ScanningForFace,
            Behaviour::RespondToSound => match self.sound_target() {
                None => Activity::Listening,
                Some(_) if self.run.succeeded => Activity::FacingSound,
                Some(_) => Activity::OrientingToSound,
            },
            Behaviour::GoToDock if self.run.dock == DockPhase::Drive => Activity::GoingToDock,
            Behaviour::GoToDock => Activity::AvoidingObstacle,
            Behaviour::Docked => Activity::Docked,
        }
    }

    fn outcome(&self, result: OutcomeResult) -> Event {
        Event::Outcome(Outcome { behaviour: self.behaviour, result })
    }

    /// Track ball and detect face: in sight, lost, search, success and failure.
    fn advance_seek(&mut self, now: f64, out: &mut Vec<Event>) {
        let ball = self.behaviour == Behaviour::TrackBall;
        let (lost_after, report) = if ball {
            (self.cfg.ball.lost_after, self.cfg.ball.report_lost_after)
        } else {
            (self.cfg.face.lost_after, self.cfg.face.report_lost_after)
        };
        let seen = self.target().cloned();
        let in_sight = seen.as_ref().is_some_and(|s| now - s.at <= lost_after && s.at >= self.run.since - lost_after);
        if in_sight && !self.run.in_sight {
            self.run.in_sight = true;
            self.run.ever_seen = true;
            self.run.failed = false;
        } else if !in_sight && self.run.in_sight {
            self.run.in_sight = false;
            self.run.search_since = now;
            self.run.settled_since = None;
            self.run.succeeded = false;
            self.run.failed = false;
        }
        if let (true, Some(s)) = (in_sight, &seen) {
            let (bearing, range) = self.relative(s.target);
            if bearing.abs() > 1e-3 {
                self.run.side = bearing.signum();
            }
            let settled = if ball {
                let c = &self.cfg.ball;
                let e = range.map(|r| r - c.approach_distance);
                if e.is_some_and(|e| e.abs() > 2.0 * c.reached_tolerance) {
                    self.run.succeeded = false;
                }
                e.is_some_and(|e| e.abs() < c.reached_tolerance) && bearing.abs() < c.centred_tolerance
            } else {
                (bearing - self.head_yaw(now)).abs() < self.cfg.face.centred_tolerance
            };
            if settled {
                let since = *self.run.settled_since.get_or_insert(now);
                let hold = if ball { self.cfg.ball.settle } else { self.cfg.face.hold_time };
                if now - since >= hold && !self.run.succeeded {
                    self.run.succeeded = true;
                    let s = if ball { Success::BallReached } else { Success::FaceHeld };
                    out.push(self.outcome(OutcomeResult::Success(s)));
                }
            } else {
                self.run.settled_since = None;
            }
        } else if !self.run.failed && now - self.run.search_since >= report {
            self.run.failed = true;
            let f = match (ball, self.run.ever_seen) {
                (true, true) => Failure::BallLost,
                (true, false) => Failure::BallNotFound,
                (false, true) => Failure::FaceLost,
                (false, false) => Failure::FaceNotFound,
            };
            out.push(self.outcome(OutcomeResult::Failure(f)));
        }
    }

    fn advance_sound(&mut self, now: f64, out: &mut Vec<Event>) {
        let Some(phi) = self.sound_target() else { return };
        let err = wrap(phi - self.theta());
        if err.abs() < self.cfg.sound.facing_tolerance {
            let since = *self.run.settled_since.get_or_insert(now);
            if now - since >= self.cfg.sound.settle && !self.run.succeeded {
                self.run.succeeded = true;
                out.push(self.outcome(OutcomeResult::Success(Success::FacedSound)));
            }
        } else {
            self.run.settled_since = None;
        }
    }

    /// The heading error towards the dock, steering past remembered obstacle points on the
    /// avoiding side: a point closer than the dock whose `clearance` circle the straight way
    /// would cross bends the way to that circle's tangent.
    fn dock_heading_error(&self) -> f64 {
        let (x, y) = self.xy();
        let d = &self.cfg.dock;
        let direct = (d.y - y).atan2(d.x - x);
        let to_dock = (d.x - x).hypot(d.y - y);
        let side = self.run.avoid_side;
        let mut heading = direct;
        for _ in 0..3 {
            for &(ox, oy) in &self.run.obstacles {
                let dist = (ox - x).hypot(oy - y);
                if dist >= to_dock {
                    continue;
                }
                let half = (self.cfg.avoid.clearance / dist).min(1.0).asin();
                let dir = (oy - y).atan2(ox - x);
                let off = wrap(heading - dir);
                if off.abs() < half {
                    heading = dir + side * half;
                }
            }
        }
        wrap(heading - self.theta())
    }

    /// Remembers what the sonar and the cliff sensors show (at most 64 points, 5 cm apart).
    fn map(&mut self, now: f64) {
        let gate = self.safety.gate(now);
        let (cx, cy) = self.camera_point();
        let gaze = self.theta() + self.head_yaw(now);
        let mut points = vec![];
        if let Some(r) = gate.obstacle.filter(|r| *r <= self.cfg.avoid.map_range) {
            points.push((cx + r * gaze.cos(), cy + r * gaze.sin()));
        }
        if gate.cliff {
            points.push((cx, cy));
        }
        for p in points {
            let known = self.run.obstacles.iter().any(|o| (o.0 - p.0).hypot(o.1 - p.1) < 0.05);
            if !known {
                if self.run.obstacles.len() >= 64 {
                    self.run.obstacles.remove(0);
                }
                self.run.obstacles.push(p);
            }
        }
    }

    fn advance_dock(&mut self, now: f64, out: &mut Vec<Event>) {
        if self.at_dock() {
            self.run.dock = DockPhase::Drive;
            self.run.retries = 0;
            if !self.run.succeeded {
                self.run.succeeded = true;
                out.push(self.outcome(OutcomeResult::Success(Success::DockReached)));
            }
            return;
        }
        if self.safety.gate(now).wheels {
            self.map(now);
        }
        let gate = self.safety.gate(now);
        let blocked = gate.wheels && (gate.cliff || gate.obstacle.is_some_and(|r| r <= self.cfg.avoid.block_range));
        let a = self.cfg.avoid.clone();
        let (x, y) = self.xy();
        let theta = self.theta();
        let start_back = |run: &mut Run, out: &mut Vec<Event>, ev: Event| {
            run.retries += 1;
            run.blocks_on_side += 1;
            if run.blocks_on_side > a.switch_side_after {
                run.avoid_side = -run.avoid_side;
                run.blocks_on_side = 1;
            }
            if run.retries == a.max_retries {
                out.push(ev);
            }
            run.dock = DockPhase::Back { until: now + a.back_time };
        };
        let failure = self.outcome(OutcomeResult::Failure(Failure::DockBlocked));
        match self.run.dock {
            DockPhase::Drive => {
                if blocked {
                    start_back(&mut self.run, out, failure);
                }
            }
            DockPhase::Back { until } => {
                if now >= until {
                    let target = wrap(theta + self.run.avoid_side * a.turn_angle);
                    let until = now + 1.0 + 2.0 * a.turn_angle / self.cfg.head.max_turn;
                    self.run.dock = DockPhase::Turn { target, until };
                }
            }
            DockPhase::Turn { target, until } => {
                if wrap(target - theta).abs() < 3.0 * DEG || now >= until {
                    let until = now + 1.0 + 2.0 * a.skirt_distance / a.skirt_speed;
                    self.run.dock = DockPhase::Skirt { x, y, until };
                }
            }
            DockPhase::Skirt { x: x0, y: y0, until } => {
                if blocked {
                    start_back(&mut self.run, out, failure);
                } else if (x - x0).hypot(y - y0) >= a.skirt_distance || now >= until {
                    self.run.dock = DockPhase::Drive;
                }
            }
        }
    }

    fn turn(&self, err: f64) -> f64 {
        let h = &self.cfg.head;
        if err.abs() < h.turn_deadband {
            0.0
        } else {
            (h.turn_gain * err).clamp(-h.max_turn, h.max_turn)
        }
    }

    /// Head yaw for a scan `t` seconds in, starting at `phase` (radians of the sweep).
    fn scan(&self, t: f64, phase: f64) -> f64 {
        let h = &self.cfg.head;
        h.scan_amplitude * (std::f64::consts::TAU * t / h.scan_period + phase).sin()
    }

    /// Search for the ball or the face: (head yaw, body turn).
    fn search(&self, now: f64) -> (f64, f64) {
        let before_turn = self.cfg.head.scan_before_turn;
        let r = &self.run;
        let t = now - r.search_since;
        let side = r.side;
        // Never seen: a full sweep first; lost: a sweep starting on the side it was last seen.
        let (phase, scan_time) = if r.ever_seen {
            (side * std::f64::consts::FRAC_PI_2, before_turn)
        } else {
            (0.0, self.cfg.head.scan_period)
        };
        if t < scan_time {
            (self.scan(t, phase), 0.0)
        } else {
            (side * 0.5 * self.cfg.head.scan_amplitude + 0.3 * self.scan(t, 0.0), side * self.cfg.head.search_turn)
        }
    }

    /// The frame to send now: the behaviour's command, then safety.
    pub fn control(&mut self, now: f64) -> ControlFrame {
        let mut joints = JOINT_DEFAULT;
        let mut cosmetic = COSMETIC_DEFAULT;
        let (mut v, mut w) = (0.0, 0.0);
        let mut brightness = 200u8;
        let t = now - self.run.since;
        match self.behaviour {
            Behaviour::Idle => brightness = 0,
            Behaviour::Play => {
                v = 0.12;
                w = 0.6;
                cosmetic[1] = 0.5 + 0.4 * (4.0 * t).sin();
            }
            Behaviour::TrackBall => {
                let c = &self.cfg.ball;
                joints[1] = c.lift;
                joints[3] = c.pitch;
                match self.ball.as_ref().filter(|_| self.run.in_sight) {
                    Some(s) => {
                        let (bearing, range) = self.relative(s.target);
                        joints[YAW] = bearing;
                        w = self.turn(bearing);
                        if let Some(r) = range {
                            let e = r - c.approach_distance;
                            if e.abs() > c.distance_deadband {
                                v = (c.speed_gain * e).clamp(-c.max_speed, c.max_speed);
                            }
                            if v > 0.0 {
                                v = if bearing.abs() > c.approach_cone { 0.0 } else { v * bearing.cos() };
                            }
                        }
                    }
                    None => (joints[YAW], w) = self.search(now),
                }
            }
            Behaviour::RespondToSound => {
                cosmetic[4] = self.cfg.sound.ears;
                cosmetic[5] = self.cfg.sound.ears;
                if let Some(phi) = self.sound_target() {
                    let err = wrap(phi - self.theta());
                    joints[YAW] = err;
                    w = self.turn(err);
                }
            }
            Behaviour::DetectFace => {
                let c = &self.cfg.face;
                joints[1] = c.lift;
                joints[3] = c.pitch;
                if (t.rem_euclid(c.blink_period)) < c.blink_time {
                    cosmetic[2] = 1.0;
                    cosmetic[3] = 1.0;
                }
                match self.face.as_ref().filter(|_| self.run.in_sight) {
                    Some(s) => {
                        let (bearing, _) = self.relative(s.target);
                        joints[YAW] = bearing;
                        let excess = bearing.signum() * (bearing.abs() - c.body_threshold).max(0.0);
                        w = self.turn(excess);
                    }
                    None => (joints[YAW], w) = self.search(now),
                }
            }
            Behaviour::GoToDock => {
                brightness = if (2.0 * t).sin() > 0.0 { 255 } else { 80 };
                let a = &self.cfg.avoid;
                match self.run.dock {
                    DockPhase::Drive => {
                        let err = self.dock_heading_error();
                        w = 2.0 * err;
                        let d = &self.cfg.dock;
                        let far = self.pose().is_some_and(|p| d.distance(&p) > d.radius);
                        v = if err.abs() < 0.5 && far { d.speed } else { 0.0 };
                    }
                    DockPhase::Back { .. } => v = -a.back_speed,
                    DockPhase::Turn { target, .. } => {
                        w = (2.0 * wrap(target - self.theta())).clamp(-self.cfg.head.max_turn, self.cfg.head.max_turn)
                    }
                    DockPhase::Skirt { .. } => v = a.skirt_speed,
                }
            }
            Behaviour::Docked => {
                cosmetic[0] = 0.6;
                cosmetic[2] = 0.6;
                cosmetic[3] = 0.6;
                joints[1] = 55.0 * DEG;
                brightness = 60;
            }
        }
        let raw = Command {
            linear: v,
            angular: w,
            joints,
            cosmetic,
            illum: [illum_word(brightness, self.behaviour.colour()); 6],
        };
        let frame = self.safety.apply(raw, now);
        self.commanded = frame.joints;
        frame
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn readings_are_found_by_their_stamps() {
        let mut h = VecDeque::new();
        for t in [1.0, 1.02, 1.04] {
            remember(&mut h, (t, 10.0 * t), t, |r| r.0);
        }
        let (a, b, f) = bracket(&h, 1.03, |r| r.0).unwrap();
        assert_eq!((a.0, b.0), (1.02, 1.04));
        assert!((f - 0.5).abs() < 1e-9);
        assert!(bracket(&h, 0.9, |r| r.0).is_none(), "older than the history");
        assert_eq!(bracket(&h, 1.08, |r| r.0).map(|x| x.0 .0), Some(1.04), "just after the newest");
        assert!(bracket(&h, 2.0, |r| r.0).is_none(), "another clock");
        // A repeated stamp replaces; a stamp going back (a clock reset) starts afresh.
        remember(&mut h, (1.04, 0.0), 1.04, |r| r.0);
        assert_eq!((h.len(), h.back().unwrap().1), (3, 0.0));
        remember(&mut h, (0.5, 0.0), 0.5, |r| r.0);
        assert_eq!(h.len(), 1);
        for i in 0..200 {
            remember(&mut h, (1.0 + f64::from(i), 0.0), 1.0 + f64::from(i), |r| r.0);
        }
        assert_eq!(h.len(), HISTORY);
    }
}
