//! What the controller perceives: the vision and hearing nodes' percepts, and the robot's own
//! sensor readings, each stamped with the robot (ROS) time it was taken ([`RosTime`]: the
//! header stamp). The controller places percepts against readings by these stamps; when they
//! arrived is the caller's wall clock, handed in separately.
//!
//! Frames: REP 103 throughout: x forward, y left, angles positive to the left (anticlockwise
//! seen from above). A camera percept's bearing is in that camera's frame; [`body_bearing`]
//! turns it into the body frame.

use miro_rl_core::time::RosTime;
use thiserror::Error;

/// Each camera looks out 27 degrees to its side of the head's axis (the spec's "27 degrees
/// divergence"; the left camera to the left).
pub const CAMERA_DIVERGENCE: f64 = 27.0 * std::f64::consts::PI / 180.0;
// Half the cameras' horizontal field of view is `Camera::HALF_FOV_H` (the shared vocabulary's).

/// The cameras are named in the shared vocabulary (`miro_rl_core::vocab`); their geometry is here.
pub use miro_rl_core::vocab::Camera;

/// Where a camera's axis points relative to the head's axis.
pub trait CameraAxis {
    /// Radians, + left.
    fn offset(self) -> f64;
}

impl CameraAxis for Camera {
    fn offset(self) -> f64 {
        match self {
            Camera::Left => CAMERA_DIVERGENCE,
            Camera::Right => -CAMERA_DIVERGENCE,
        }
    }
}

/// Wraps an angle to [-pi, pi).
pub fn wrap(a: f64) -> f64 {
    (a + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
}

/// A bearing seen by `camera` (radians in the camera frame, + left) as a bearing in the body
/// frame, with the head turned by `head_yaw` (the yaw joint, + left). Parallax between the
/// cameras, the neck and the body centre is ignored: it is small next to the distances the
/// behaviours work at, and the controller closes the loop on the percepts anyway.
pub fn body_bearing(camera: Camera, bearing: f64, head_yaw: f64) -> f64 {
    wrap(bearing + camera.offset() + head_yaw)
}

/// The ball, from issue 4's `ball` topic.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BallPercept {
    pub camera: Camera,
    /// Radians, camera frame, + left.
    pub bearing: f64,
    /// Radians, camera frame, + up.
    pub elevation: f64,
    /// Distance from the camera, metres, when the detector could estimate it (from the ball's
    /// known diameter).
    pub range_m: Option<f64>,
    /// When the image was taken.
    pub t: RosTime,
}

/// One face, from issue 4's `faces` topic.
#[derive(Debug, Clone, PartialEq)]
pub struct FacePercept {
    pub camera: Camera,
    pub bearing: f64,
    pub elevation: f64,
    /// The face's width as a share of the image width, 0..1.
    pub size: f64,
    /// The recognised person id or track id ("" when none).
    pub id: String,
    pub t: RosTime,
}

/// A sound event, from the hearing node's `sound` topic.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SoundPercept {
    /// Radians in the head frame, + left (0 straight ahead of the head).
    pub azimuth: f64,
    /// 0..1.
    pub confidence: f64,
    pub t: RosTime,
}

/// `sensors/odom`'s pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OdomReading {
    pub x: f64,
    pub y: f64,
    pub theta: f64,
    pub t: RosTime,
}

/// `sensors/kinematic_joints`: sensed lift, yaw and pitch, radians.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointReading {
    pub lift: f64,
    pub yaw: f64,
    pub pitch: f64,
    pub t: RosTime,
}

/// `sensors/cliff` (Float32MultiArray `[left, right]`): 0..1, high means floor present.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CliffReading {
    pub left: f32,
    pub right: f32,
    pub t: RosTime,
}

/// `sensors/sonar` (sensor_msgs/Range): metres. MiRo's sonar reads about 0.03-1.0 m; 0, +inf
/// and readings beyond 1.0 m mean nothing is in range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SonarReading {
    pub range: f32,
    pub t: RosTime,
}

/// Beyond this the sonar sees nothing, metres.
pub const SONAR_MAX: f64 = 1.0;

impl SonarReading {
    /// The distance to something in front, if the sonar sees anything.
    pub fn obstacle(&self) -> Option<f64> {
        let r = f64::from(self.range);
        (r > 0.0 && r <= SONAR_MAX).then_some(r)
    }
}

/// Why a percept or reading was refused (it is not used, nothing else changes).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum BadInput {
    #[error("{what}: {field} is {value}, not a finite number")]
    NotFinite { what: &'static str, field: &'static str, value: f64 },
    #[error("{what}: {field} {value} is outside [{lo}, {hi}]")]
    OutOfRange { what: &'static str, field: &'static str, value: f64, lo: f64, hi: f64 },
}

fn finite(what: &'static str, field: &'static str, value: f64) -> Result<(), BadInput> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(BadInput::NotFinite { what, field, value })
    }
}

fn within(what: &'static str, field: &'static str, value: f64, lo: f64, hi: f64) -> Result<(), BadInput> {
    finite(what, field, value)?;
    if (lo..=hi).contains(&value) {
        Ok(())
    } else {
        Err(BadInput::OutOfRange { what, field, value, lo, hi })
    }
}

const PI: f64 = std::f64::consts::PI;

impl BallPercept {
    pub fn check(&self) -> Result<(), BadInput> {
        within("ball", "bearing", self.bearing, -PI, PI)?;
        within("ball", "elevation", self.elevation, -PI, PI)?;
        if let Some(r) = self.range_m {
            within("ball", "range_m", r, 0.0, 100.0)?;
        }
        finite("ball", "t", self.t.secs())
    }
}

impl FacePercept {
    pub fn check(&self) -> Result<(), BadInput> {
        within("face", "bearing", self.bearing, -PI, PI)?;
        within("face", "elevation", self.elevation, -PI, PI)?;
        within("face", "size", self.size, 0.0, 1.0)?;
        finite("face", "t", self.t.secs())
    }
}

impl SoundPercept {
    pub fn check(&self) -> Result<(), BadInput> {
        within("sound", "azimuth", self.azimuth, -PI - 1e-9, PI + 1e-9)?;
        within("sound", "confidence", self.confidence, 0.0, 1.0)?;
        finite("sound", "t", self.t.secs())
    }
}

impl OdomReading {
    pub fn check(&self) -> Result<(), BadInput> {
        within("odom", "x", self.x, -1e6, 1e6)?;
        within("odom", "y", self.y, -1e6, 1e6)?;
        finite("odom", "theta", self.theta)?;
        finite("odom", "t", self.t.secs())
    }
}

impl JointReading {
    pub fn check(&self) -> Result<(), BadInput> {
        within("joints", "lift", self.lift, -PI, PI)?;
        within("joints", "yaw", self.yaw, -PI, PI)?;
        within("joints", "pitch", self.pitch, -PI, PI)?;
        finite("joints", "t", self.t.secs())
    }
}

impl CliffReading {
    pub fn check(&self) -> Result<(), BadInput> {
        // A little over 1 is tolerated (rounding on the robot); the controller clamps.
        within("cliff", "left", f64::from(self.left), 0.0, 1.05)?;
        within("cliff", "right", f64::from(self.right), 0.0, 1.05)?;
        finite("cliff", "t", self.t.secs())
    }
}

impl SonarReading {
    pub fn check(&self) -> Result<(), BadInput> {
        let r = f64::from(self.range);
        if r.is_nan() {
            return Err(BadInput::NotFinite { what: "sonar", field: "range", value: r });
        }
        // +inf is allowed: sensor_msgs/Range's "nothing in range".
        if r < 0.0 {
            return Err(BadInput::OutOfRange { what: "sonar", field: "range", value: r, lo: 0.0, hi: f64::INFINITY });
        }
        finite("sonar", "t", self.t.secs())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const T0: RosTime = RosTime::from_secs(0.0);

    const DEG: f64 = PI / 180.0;

    #[test]
    fn camera_bearings_become_body_bearings() {
        // Straight along the left camera's axis, head centred: 27 degrees left of the body axis.
        assert!((body_bearing(Camera::Left, 0.0, 0.0) - 27.0 * DEG).abs() < 1e-12);
        assert!((body_bearing(Camera::Right, 0.0, 0.0) + 27.0 * DEG).abs() < 1e-12);
        // Straight ahead of the body is -27 degrees in the left camera and +27 in the right one.
        assert!(body_bearing(Camera::Left, -27.0 * DEG, 0.0).abs() < 1e-12);
        assert!(body_bearing(Camera::Right, 27.0 * DEG, 0.0).abs() < 1e-12);
        // Head turned 30 degrees left, 10 degrees left in the left camera: 67 degrees left.
        assert!((body_bearing(Camera::Left, 10.0 * DEG, 30.0 * DEG) - 67.0 * DEG).abs() < 1e-12);
        // Head turned right, right camera, looking far right: wraps past behind.
        let b = body_bearing(Camera::Right, -60.0 * DEG, -55.0 * DEG);
        assert!((b + 142.0 * DEG).abs() < 1e-12, "{}", b / DEG);
        let b = body_bearing(Camera::Left, 100.0 * DEG, 55.0 * DEG);
        assert!((b - (182.0 - 360.0) * DEG).abs() < 1e-9, "{}", b / DEG);
        assert_eq!(Camera::Left.label(), "left");
        assert_eq!("right".parse::<Camera>().unwrap(), Camera::Right);
    }

    #[test]
    fn bad_readings_are_refused() {
        let ball = BallPercept { camera: Camera::Left, bearing: f64::NAN, elevation: 0.0, range_m: None, t: T0 };
        assert!(matches!(ball.check(), Err(BadInput::NotFinite { field: "bearing", .. })));
        let ball = BallPercept { bearing: 0.1, range_m: Some(-1.0), ..ball };
        assert!(ball.check().is_err());
        assert!(BallPercept { range_m: Some(0.5), ..ball }.check().is_ok());
        assert!(CliffReading { left: 2.0, right: 0.5, t: T0 }.check().is_err());
        assert!(SonarReading { range: f32::INFINITY, t: T0 }.check().is_ok());
        assert!(SonarReading { range: f32::NAN, t: T0 }.check().is_err());
        assert_eq!(SonarReading { range: 0.0, t: T0 }.obstacle(), None);
        assert_eq!(SonarReading { range: 2.0, t: T0 }.obstacle(), None);
        assert_eq!(SonarReading { range: 0.5, t: T0 }.obstacle(), Some(0.5));
        assert!(OdomReading { x: 0.0, y: f64::INFINITY, theta: 0.0, t: T0 }.check().is_err());
        let e = SoundPercept { azimuth: 0.0, confidence: 1.5, t: T0 }.check().unwrap_err();
        assert!(e.to_string().contains("confidence 1.5 is outside"), "{e}");
    }
}
