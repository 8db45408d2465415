//! The robot's behaviours, the control frame (`Command`) the bridge sends to `control/*`, the
//! body pose, and where the dock is (MiRo-E has no dock: it "goes to charge" by driving to a
//! configured place on odometry and asking for a charge). What each behaviour does, closed-loop
//! on the percepts, is [`crate::controller`].

use serde::{Deserialize, Serialize};
use strum::{EnumIter, EnumString, IntoStaticStr};

use miro_rl_core::vocab::Mode;

/// What the robot is set to do. Its snake_case label is the `behaviour` of MotionState and
/// BehaviourStatus (one of `miro_e::vocab`'s words).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, IntoStaticStr, EnumString, EnumIter)]
#[serde(rename_all = "snake_case")]
#[strum(serialize_all = "snake_case")]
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
        self.into()
    }

    pub fn from_label(s: &str) -> Option<Self> {
        s.parse().ok()
    }

    /// The energy mode the battery learner is told (MotionState.energy_mode): charging only
    /// when docked.
    pub fn energy_mode(self) -> Mode {
        if self == Behaviour::Docked {
            Mode::Charging
        } else {
            Mode::Playing
        }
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
