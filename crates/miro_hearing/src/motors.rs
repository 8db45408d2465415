//! Whether the robot's own motors run (they are loud: the hearing ignores or flags what it hears
//! meanwhile), from what the robot senses of itself: the wheels from odometry's speeds, the head
//! from the sensed joints' speed.

use miro_rl_core::config::{check_range, ConfigError, Validate};
use miro_rl_core::time::{Clocked, RosTime};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// What the robot's own motors are doing (from its joint and wheel feedback or commands).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct Motors {
    pub wheels_moving: bool,
    pub joints_moving: bool,
}

impl Motors {
    pub fn any(self) -> bool {
        self.wheels_moving || self.joints_moving
    }
}

/// Above these the robot's own motors count as running (the hearing node's `~motors`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MotorThresholds {
    /// m/s of |odometry twist.linear.x|.
    pub wheel_speed: f64,
    /// rad/s of |odometry twist.angular.z|.
    pub turn_speed: f64,
    /// rad/s of the fastest sensed lift, yaw or pitch.
    pub joint_speed: f64,
}

impl Default for MotorThresholds {
    fn default() -> Self {
        MotorThresholds { wheel_speed: 0.01, turn_speed: 0.05, joint_speed: 0.1 }
    }
}

impl Validate for MotorThresholds {
    fn validate(&self, prefix: &str) -> Result<(), ConfigError> {
        check_range(prefix, "wheel_speed", self.wheel_speed, 0.0, 10.0, true)?;
        check_range(prefix, "turn_speed", self.turn_speed, 0.0, 100.0, true)?;
        check_range(prefix, "joint_speed", self.joint_speed, 0.0, 100.0, true)
    }
}

impl MotorThresholds {
    /// Whether the wheels run at forward speed `linear` (m/s) and turn rate `angular` (rad/s).
    pub fn wheels_moving(&self, linear: f64, angular: f64) -> bool {
        linear.abs() > self.wheel_speed || angular.abs() > self.turn_speed
    }

    /// Whether the head's motors run with the fastest joint at `speed` rad/s.
    pub fn joints_moving(&self, speed: f64) -> bool {
        speed.abs() > self.joint_speed
    }
}

/// Motor feedback that cannot be used.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum MotorRefusal {
    #[error("odometry with a velocity of {linear} m/s, {angular} rad/s")]
    Odometry { linear: f64, angular: f64 },
    #[error("kinematic_joints with positions {0:?} (expected 4 finite angles: tilt, lift, yaw, pitch)")]
    Joints(Vec<f64>),
}

/// The motors' state, followed from odometry and the sensed joints. The head's speed is the
/// fastest change of lift, yaw or pitch between two joint readings over the time between them;
/// the first reading (and one at a time not after the last) keeps the head's state as it was.
#[derive(Debug, Clone)]
pub struct MotorState {
    thresholds: MotorThresholds,
    motors: Motors,
    /// The last sensed lift, yaw and pitch, and their time.
    joints: Option<([f64; 3], RosTime)>,
}

impl MotorState {
    pub fn new(thresholds: MotorThresholds) -> Self {
        MotorState { thresholds, motors: Motors::default(), joints: None }
    }

    pub fn motors(&self) -> Motors {
        self.motors
    }

    /// The head's yaw (rad) of the last joint reading, if any.
    pub fn head_yaw(&self) -> Option<f64> {
        self.joints.map(|(q, _)| q[1])
    }

    /// Odometry's speeds. `Ok(Some(motors))` when the motors' state changed.
    pub fn odometry(&mut self, linear: f64, angular: f64) -> Result<Option<Motors>, MotorRefusal> {
        if !(linear.is_finite() && angular.is_finite()) {
            return Err(MotorRefusal::Odometry { linear, angular });
        }
        let wheels_moving = self.thresholds.wheels_moving(linear, angular);
        Ok(self.set(Motors { wheels_moving, ..self.motors }))
    }

    /// The sensed joints (tilt, lift, yaw, pitch, rad) at `now`. `Ok(Some(motors))` when the
    /// motors' state changed.
    pub fn joints(&mut self, positions: &[f64], now: RosTime) -> Result<Option<Motors>, MotorRefusal> {
        if positions.len() != 4 || positions.iter().any(|p| !p.is_finite()) || !now.is_finite() {
            return Err(MotorRefusal::Joints(positions.to_vec()));
        }
        let p = [positions[1], positions[2], positions[3]];
        let joints_moving = match self.joints {
            Some((q, t)) if now > t => {
                let speed = p.iter().zip(q).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max) / (now - t);
                self.thresholds.joints_moving(speed)
            }
            _ => self.motors.joints_moving,
        };
        self.joints = Some((p, now));
        Ok(self.set(Motors { joints_moving, ..self.motors }))
    }

    fn set(&mut self, m: Motors) -> Option<Motors> {
        (m != self.motors).then(|| {
            self.motors = m;
            m
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn t(secs: f64) -> RosTime {
        RosTime::from_secs(secs)
    }

    fn state() -> MotorState {
        MotorState::new(MotorThresholds::default())
    }

    #[test]
    fn the_wheels_run_above_either_speed_threshold() {
        let mut m = state();
        assert_eq!(m.odometry(0.005, 0.0), Ok(None), "creeping: still quiet, nothing changed");
        let on = m.odometry(0.02, 0.0).unwrap().expect("a change");
        assert!(on.wheels_moving && !on.joints_moving && on.any());
        assert_eq!(m.odometry(-0.3, 0.0), Ok(None), "backwards counts too, and is no change");
        assert_eq!(m.odometry(0.0, 0.0), Ok(Some(Motors::default())));
        assert!(m.odometry(0.0, -0.06).unwrap().unwrap().wheels_moving, "turning on the spot");
        assert_eq!(m.odometry(0.0, 0.05), Ok(Some(Motors::default())), "at the threshold is not above it");
    }

    #[test]
    fn the_head_runs_when_a_joint_moves_faster_than_the_threshold() {
        let mut m = state();
        // The first reading has no speed: the head's state stays as it was (still).
        assert_eq!(m.joints(&[0.0, 0.6, 0.0, 0.1], t(1.0)), Ok(None));
        assert_eq!(m.head_yaw(), Some(0.0));
        // Yaw 0.01 rad in 20 ms: 0.5 rad/s.
        let on = m.joints(&[0.0, 0.6, 0.01, 0.1], t(1.02)).unwrap().expect("a change");
        assert!(on.joints_moving && !on.wheels_moving);
        // Pitch 1 mrad in 20 ms: 0.05 rad/s, under 0.1: stopped.
        assert_eq!(m.joints(&[0.0, 0.6, 0.01, 0.101], t(1.04)), Ok(Some(Motors::default())));
        // The tilt (index 0) is not a motor the hearing counts.
        assert_eq!(m.joints(&[1.0, 0.6, 0.01, 0.101], t(1.06)), Ok(None));
        assert_eq!(m.head_yaw(), Some(0.01));
    }

    #[test]
    fn a_joint_reading_at_the_same_time_keeps_the_head_state() {
        let mut m = state();
        m.joints(&[0.0, 0.0, 0.0, 0.0], t(2.0)).unwrap();
        m.joints(&[0.0, 0.0, 0.1, 0.0], t(2.02)).unwrap();
        assert!(m.motors().joints_moving);
        // Same time (or earlier): no speed can be measured; the state is kept, the reading taken.
        assert_eq!(m.joints(&[0.0, 0.0, 0.1, 0.0], t(2.02)), Ok(None));
        assert_eq!(m.joints(&[0.0, 0.0, 0.1, 0.0], t(1.0)), Ok(None));
        assert!(m.motors().joints_moving);
        // Held still from there: stopped.
        assert_eq!(m.joints(&[0.0, 0.0, 0.1, 0.0], t(1.02)), Ok(Some(Motors::default())));
    }

    #[test]
    fn wheels_and_head_are_followed_apart() {
        let mut m = state();
        m.odometry(0.2, 0.0).unwrap();
        m.joints(&[0.0, 0.0, 0.0, 0.0], t(0.0)).unwrap();
        let both = m.joints(&[0.0, 0.0, 0.0, 0.5], t(0.02)).unwrap().unwrap();
        assert!(both.wheels_moving && both.joints_moving);
        let head_only = m.odometry(0.0, 0.0).unwrap().unwrap();
        assert!(!head_only.wheels_moving && head_only.joints_moving && head_only.any());
    }

    #[test]
    fn bad_feedback_is_refused_and_changes_nothing() {
        let mut m = state();
        m.odometry(0.2, 0.0).unwrap();
        assert!(matches!(m.odometry(f64::NAN, 0.0), Err(MotorRefusal::Odometry { .. })));
        assert!(m.odometry(0.0, f64::INFINITY).is_err());
        assert!(m.motors().wheels_moving, "a refused reading does not stop the wheels");
        assert_eq!(m.joints(&[0.0; 3], t(1.0)), Err(MotorRefusal::Joints(vec![0.0; 3])));
        assert!(m.joints(&[0.0, f64::NAN, 0.0, 0.0], t(1.0)).is_err());
        assert!(m.joints(&[0.0; 4], t(f64::NAN)).is_err());
        assert_eq!(m.head_yaw(), None, "no refused reading was taken");
        let e = m.odometry(f64::NAN, 1.0).unwrap_err().to_string();
        assert!(e.contains("NaN m/s"), "{e}");
    }

    #[test]
    fn thresholds_are_validated_by_key() {
        MotorThresholds::default().validate("motors").unwrap();
        let bad = MotorThresholds { joint_speed: 0.0, ..MotorThresholds::default() };
        assert_eq!(bad.validate("motors").unwrap_err().key, "motors.joint_speed");
        let bad = MotorThresholds { wheel_speed: f64::NAN, ..MotorThresholds::default() };
        assert_eq!(bad.validate("motors").unwrap_err().key, "motors.wheel_speed");
    }
}
