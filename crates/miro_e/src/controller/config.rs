//! The controller's configuration: one section per concern (`controller.<key>` in the YAML),
//! each validated with errors that name the key.

use miro_rl_core::config::{check_range, join, ConfigError, Validate};
use serde::{Deserialize, Serialize};

use super::{DEG, YAW};
use crate::behaviour::DockConfig;
use crate::limits::{JOINT_MAX, JOINT_MIN};
use crate::safety::SafetyConfig;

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
