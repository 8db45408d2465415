//! The robot's behaviours as commands: what the bridge sends to `control/*` for each one.
//! First versions are simple open-loop motions; go to dock drives to a configured place on
//! odometry (MiRo-E has no dock: it "goes to charge" by driving there and asking for a charge).

use serde::{Deserialize, Serialize};

use crate::limits::{clamp_cosmetic, clamp_joints, clip_velocity, illum_word, COSMETIC_DEFAULT, JOINT_DEFAULT};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Behaviour {
    /// Nothing to do: stand still, LEDs off.
    Idle,
    /// Play with no particular engagement: a slow loop on the spot.
    Play,
    TrackBall,
    RespondToSound,
    DetectFace,
    /// Drive to the charging place.
    GoToDock,
    /// At the charging place: stand still, eyes half closed, asking for a charge.
    Docked,
}

impl Behaviour {
    pub const ALL: [Behaviour; 7] = [
        Behaviour::Idle,
        Behaviour::Play,
        Behaviour::TrackBall,
        Behaviour::RespondToSound,
        Behaviour::DetectFace,
        Behaviour::GoToDock,
        Behaviour::Docked,
    ];

    pub fn label(self) -> &'static str {
        match self {
            Behaviour::Idle => "idle",
            Behaviour::Play => "play",
            Behaviour::TrackBall => "track_ball",
            Behaviour::RespondToSound => "respond_to_sound",
            Behaviour::DetectFace => "detect_face",
            Behaviour::GoToDock => "go_to_dock",
            Behaviour::Docked => "docked",
        }
    }

    pub fn from_label(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|b| b.label() == s)
    }

    /// The LED colour a behaviour shows (RGB), so a person (or the mock's scripted user) can see
    /// what the robot is doing.
    pub fn colour(self) -> u32 {
        match self {
            Behaviour::Idle => 0x000000,
            Behaviour::Play => 0xFFFFFF,
            Behaviour::TrackBall => 0x0000FF,
            Behaviour::RespondToSound => 0x00FF00,
            Behaviour::DetectFace => 0xFFC000,
            Behaviour::GoToDock => 0xFF0000,
            Behaviour::Docked => 0x800000,
        }
    }

    /// The behaviour an LED frame shows, if it shows one (read off the first LED's colour).
    pub fn from_illum(illum: &[u32]) -> Option<Self> {
        let first = *illum.first()?;
        if first >> 24 == 0 {
            return Some(Behaviour::Idle);
        }
        Self::ALL.into_iter().find(|b| *b != Behaviour::Idle && b.colour() == first & 0x00FF_FFFF)
    }
}

/// A 2D pose on the odometry frame.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Pose {
    pub x: f64,
    pub y: f64,
    pub theta: f64,
}

/// One control frame, already inside the robot's limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Command {
    pub linear: f64,
    pub angular: f64,
    pub joints: [f64; 4],
    pub cosmetic: [f64; 6],
    pub illum: [u32; 6],
}

/// Where the robot charges, and when it counts as there.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DockConfig {
    pub x: f64,
    pub y: f64,
    /// Within this distance, metres, the robot is at the dock.
    pub radius: f64,
    /// Driving speed towards it, m/s.
    pub speed: f64,
}

impl Default for DockConfig {
    fn default() -> Self {
        DockConfig { x: 0.0, y: 0.0, radius: 0.12, speed: 0.2 }
    }
}

impl miro_rl_core::config::Validate for DockConfig {
    fn validate(&self, p: &str) -> Result<(), miro_rl_core::config::ConfigError> {
        use miro_rl_core::config::{check_finite, check_range};
        check_finite(p, "x", self.x)?;
        check_finite(p, "y", self.y)?;
        check_range(p, "radius", self.radius, 0.0, 10.0, true)?;
        check_range(p, "speed", self.speed, 0.0, crate::limits::MAX_LINEAR, true)
    }
}

impl DockConfig {
    pub fn distance(&self, pose: &Pose) -> f64 {
        (self.x - pose.x).hypot(self.y - pose.y)
    }
}

fn wrap(a: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    (a + std::f64::consts::PI).rem_euclid(two_pi) - std::f64::consts::PI
}

/// The command for `behaviour`, `t` seconds after it started, at `pose`.
pub fn command(behaviour: Behaviour, t: f64, pose: &Pose, dock: &DockConfig) -> Command {
    let mut joints = JOINT_DEFAULT;
    let mut cosmetic = COSMETIC_DEFAULT;
    let (mut v, mut w) = (0.0, 0.0);
    let mut brightness = 200u8;
    match behaviour {
        Behaviour::Idle => brightness = 0,
        Behaviour::Play => {
            v = 0.12;
            w = 0.6;
            cosmetic[1] = 0.5 + 0.4 * (4.0 * t).sin(); // wag
        }
        Behaviour::TrackBall => {
            // Look down and sweep the head for the ball, creeping forward.
            joints[1] = 45f64.to_radians();
            joints[2] = 0.6 * (1.2 * t).sin();
            v = 0.05;
            w = 0.4 * (0.6 * t).sin();
        }
        Behaviour::RespondToSound => {
            // Ears up, turn one way then the other towards where a sound could be.
            cosmetic[4] = 0.8;
            cosmetic[5] = 0.8;
            w = 1.2 * (0.8 * t).sin();
            joints[2] = 0.3 * (0.8 * t).sin();
        }
        Behaviour::DetectFace => {
            // Head up, slow scan at face height, wheels still.
            joints[1] = 15f64.to_radians();
            joints[3] = (-15f64).to_radians();
            joints[2] = 0.8 * (0.5 * t).sin();
            cosmetic[2] = 0.0;
            cosmetic[3] = 0.0;
        }
        Behaviour::GoToDock => {
            let heading = (dock.y - pose.y).atan2(dock.x - pose.x);
            let err = wrap(heading - pose.theta);
            w = 2.0 * err;
            v = if err.abs() < 0.5 && dock.distance(pose) > dock.radius { dock.speed } else { 0.0 };
            brightness = if (2.0 * t).sin() > 0.0 { 255 } else { 80 };
        }
        Behaviour::Docked => {
            cosmetic[0] = 0.6; // droop
            cosmetic[2] = 0.6;
            cosmetic[3] = 0.6;
            joints[1] = 55f64.to_radians();
            brightness = 60;
        }
    }
    let (linear, angular) = clip_velocity(v, w);
    Command {
        linear,
        angular,
        joints: clamp_joints(joints),
        cosmetic: clamp_cosmetic(cosmetic),
        illum: [illum_word(brightness, behaviour.colour()); 6],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::limits::{JOINT_MAX, JOINT_MIN, MAX_ANGULAR, MAX_LINEAR};

    #[test]
    fn every_command_is_inside_the_limits_and_shows_its_behaviour() {
        let dock = DockConfig::default();
        for b in Behaviour::ALL {
            for i in 0..200 {
                let t = i as f64 * 0.1;
                let pose = Pose { x: (t * 3.1).sin() * 2.0, y: (t * 1.7).cos() * 2.0, theta: t };
                let c = command(b, t, &pose, &dock);
                assert!(c.linear.abs() <= MAX_LINEAR && c.angular.abs() <= MAX_ANGULAR);
                for j in 0..4 {
                    assert!(c.joints[j] >= JOINT_MIN[j] && c.joints[j] <= JOINT_MAX[j]);
                }
                assert!(c.cosmetic.iter().all(|x| (0.0..=1.0).contains(x)));
                assert_eq!(Behaviour::from_illum(&c.illum), Some(b), "{b:?}");
            }
        }
    }

    #[test]
    fn go_to_dock_gets_there() {
        let dock = DockConfig::default();
        let mut pose = Pose { x: 1.5, y: -0.8, theta: 2.0 };
        let dt = 0.02;
        let mut t = 0.0;
        while dock.distance(&pose) > dock.radius && t < 60.0 {
            let c = command(Behaviour::GoToDock, t, &pose, &dock);
            pose.theta += c.angular * dt;
            pose.x += c.linear * pose.theta.cos() * dt;
            pose.y += c.linear * pose.theta.sin() * dt;
            t += dt;
        }
        assert!(dock.distance(&pose) <= dock.radius, "still {} m away after {t} s", dock.distance(&pose));
    }
}
