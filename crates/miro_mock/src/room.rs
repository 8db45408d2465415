//! The mock robot's surroundings, without ROS: a floor with edges (a table top), walls and
//! obstacles, a ball, and sound sources, from config (the mock's `world:` section). The cliff
//! and sonar readings and the ball percept come from [`miro_e::sim`]'s geometry (the same code
//! the behaviour tests close their loop through); this adds what the mock needs on top: falling
//! off an edge, the closest approaches a test checks, and when each sound source sounds.
//!
//! Frames: the odometry (world) frame, REP 103, metres and radians.

use miro_rl_core::config::{check_finite, check_range, join, ConfigError, Validate};
use miro_rl_core::time::RosTime;
use rand::Rng;
use serde::{Deserialize, Serialize};

use miro_e::behaviour::Pose;
use miro_e::percept::{BallPercept, CliffReading, SonarReading};
use miro_e::sim::{Edge, Mover, Obstacle, Sim, SimConfig, Wall};

/// What a sound source plays. Read from a plain string (`noise`, `voice`), so that rosrust's
/// params (which cannot carry an enum) can hold it too.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SoundKind {
    /// A burst of white noise (a clap, a knock).
    Noise,
    /// A voice-like harmonic tone with vibrato.
    Voice,
}

/// A sound source at a world position that sounds now and then.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SoundSource {
    pub x: f64,
    pub y: f64,
    /// Height above the floor, m. Default 0.3 (about the ears' height).
    #[serde(default = "default_height")]
    pub z: f64,
    pub kind: SoundKind,
    /// First sound this long after the mock starts, s.
    #[serde(default = "default_first")]
    pub first: f64,
    /// Then one every this many seconds (0: only once).
    #[serde(default)]
    pub every: f64,
    /// Each lasts this long, s.
    #[serde(default = "default_duration")]
    pub duration: f64,
    /// RMS at 1 m, counts of full scale 32768.
    #[serde(default = "default_level")]
    pub level: f64,
    /// Fundamental of a voice, Hz.
    #[serde(default = "default_f0")]
    pub f0: f64,
}

impl<'de> Deserialize<'de> for SoundKind {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        match String::deserialize(d)?.as_str() {
            "noise" => Ok(SoundKind::Noise),
            "voice" => Ok(SoundKind::Voice),
            other => Err(serde::de::Error::custom(format!("sound kind {other:?} is neither noise nor voice"))),
        }
    }
}

fn default_height() -> f64 {
    0.3
}
fn default_first() -> f64 {
    2.0
}
fn default_duration() -> f64 {
    0.3
}
fn default_level() -> f64 {
    2000.0
}
fn default_f0() -> f64 {
    180.0
}

impl SoundSource {
    /// The start times of this source's sounds in `[from, to)`, in order.
    pub fn starts_between(&self, from: f64, to: f64) -> Vec<f64> {
        if self.every <= 0.0 {
            return if (from..to).contains(&self.first) { vec![self.first] } else { vec![] };
        }
        let k0 = ((from - self.first) / self.every).ceil().max(0.0) as u64;
        (k0..).map(|k| self.first + k as f64 * self.every).take_while(|t| *t < to).collect()
    }
}

impl Validate for SoundSource {
    fn validate(&self, p: &str) -> Result<(), ConfigError> {
        check_finite(p, "x", self.x)?;
        check_finite(p, "y", self.y)?;
        check_range(p, "z", self.z, 0.0, 10.0, false)?;
        check_range(p, "first", self.first, 0.0, 1e6, false)?;
        check_range(p, "every", self.every, 0.0, 1e6, false)?;
        if self.every > 0.0 && self.every < self.duration {
            return Err(ConfigError::new(join(p, "every"), "must be at least the duration (or 0: once)"));
        }
        check_range(p, "duration", self.duration, 0.0, 60.0, true)?;
        check_range(p, "level", self.level, 0.0, 1e6, false)?;
        check_range(p, "f0", self.f0, 50.0, 2000.0, false)
    }
}

/// The mock's world. Key `world`; every field has a default (an open floor, nothing in it).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RoomConfig {
    /// Table edges: beyond each the floor ends (and the robot falls if its centre goes over).
    pub edges: Vec<Edge>,
    pub walls: Vec<Wall>,
    pub obstacles: Vec<Obstacle>,
    /// The ball on the floor, if any (the mock's cameras draw it; `~publish_ball` reports it).
    pub ball: Option<Mover>,
    pub sounds: Vec<SoundSource>,
    /// RMS of the microphones' background noise, counts.
    pub noise_rms: f64,
    /// The sensors' geometry (cliff sensor positions, sonar cone, ...).
    pub sensors: SimConfig,
}

impl Default for RoomConfig {
    fn default() -> Self {
        RoomConfig {
            edges: vec![],
            walls: vec![],
            obstacles: vec![],
            ball: None,
            sounds: vec![],
            noise_rms: 60.0,
            sensors: SimConfig::default(),
        }
    }
}

impl RoomConfig {
    /// The mock node's default world (its `~world`, config/mock.yaml): an open floor, the ball
    /// at (0.9, 0.3), a clap every 5 s from front left and a voice every 9 s from behind right.
    pub fn demo() -> Self {
        let source = |x, y, z, kind, first, every, duration, level| SoundSource {
            x,
            y,
            z,
            kind,
            first,
            every,
            duration,
            level,
            f0: default_f0(),
        };
        RoomConfig {
            ball: Some(Mover::at(0.9, 0.3)),
            sounds: vec![
                source(1.0, 1.2, 0.4, SoundKind::Noise, 3.0, 5.0, 0.2, 2500.0),
                source(-0.5, -1.0, 1.2, SoundKind::Voice, 5.5, 9.0, 0.6, 1500.0),
            ],
            ..RoomConfig::default()
        }
    }
}

impl Validate for RoomConfig {
    fn validate(&self, p: &str) -> Result<(), ConfigError> {
        for (i, e) in self.edges.iter().enumerate() {
            let k = join(p, &format!("edges[{i}]"));
            for (f, v) in [("x", e.x), ("y", e.y), ("nx", e.nx), ("ny", e.ny)] {
                check_finite(&k, f, v)?;
            }
            if e.nx.hypot(e.ny) < 1e-9 {
                return Err(ConfigError::new(join(&k, "nx"), "the normal (nx, ny) must not be zero"));
            }
        }
        for (i, w) in self.walls.iter().enumerate() {
            let k = join(p, &format!("walls[{i}]"));
            for (f, v) in [("x0", w.x0), ("y0", w.y0), ("x1", w.x1), ("y1", w.y1)] {
                check_finite(&k, f, v)?;
            }
        }
        for (i, o) in self.obstacles.iter().enumerate() {
            let k = join(p, &format!("obstacles[{i}]"));
            check_finite(&k, "x", o.x)?;
            check_finite(&k, "y", o.y)?;
            check_range(&k, "radius", o.radius, 0.0, 10.0, true)?;
        }
        if let Some(b) = &self.ball {
            let k = join(p, "ball");
            for (f, v) in [("x", b.x), ("y", b.y), ("vx", b.vx), ("vy", b.vy)] {
                check_finite(&k, f, v)?;
            }
        }
        for (i, s) in self.sounds.iter().enumerate() {
            s.validate(&join(p, &format!("sounds[{i}]")))?;
        }
        check_range(p, "noise_rms", self.noise_rms, 0.0, 10000.0, false)?;
        let s = join(p, "sensors");
        check_range(&s, "camera_offset", self.sensors.camera_offset, 0.0, 0.5, false)?;
        check_range(&s, "floor_level", f64::from(self.sensors.floor_level), 0.0, 1.0, true)?;
        check_range(&s, "edge_blur", self.sensors.edge_blur, 0.0, 0.2, true)?;
        check_range(&s, "sonar_half_angle", self.sensors.sonar_half_angle, 0.0, 1.5, true)?;
        check_range(&s, "sonar_min", self.sensors.sonar_min, 0.0, 1.0, false)?;
        for (i, (x, y)) in self.sensors.cliff_sensors.iter().enumerate() {
            for (j, v) in [*x, *y].into_iter().enumerate() {
                check_range(&s, &format!("cliff_sensors[{i}][{j}]"), v, -0.5, 0.5, false)?;
            }
        }
        check_range(&s, "joint_rate", self.sensors.joint_rate, 0.0, 100.0, true)?;
        check_range(&s, "bearing_noise", self.sensors.bearing_noise, 0.0, 1.0, false)?;
        check_range(&s, "range_noise", self.sensors.range_noise, 0.0, 1.0, false)?;
        check_range(&s, "face_height", self.sensors.face_height, -5.0, 5.0, false)
    }
}

/// The world round the mock's body: updated with the body's pose and head joints each step.
#[derive(Debug, Clone)]
pub struct Room {
    sim: Sim,
    /// The robot's centre went over an edge (it fell; the mock stops it). Sticky.
    pub fell: bool,
    /// How many times it fell.
    pub falls: u32,
    /// Closest the body's centre came to an edge since [`Room::reset_margins`], m (+inf: no edges).
    pub edge_margin: f64,
    /// Closest a cliff sensor came to (negative: went beyond) an edge, m.
    pub sensor_margin: f64,
    /// Closest the body's centre came to a wall or obstacle surface, m.
    pub clearance: f64,
    down: bool,
}

impl Room {
    /// A room from a validated config, with the robot at `pose`.
    pub fn new(cfg: &RoomConfig, pose: Pose) -> Self {
        let mut sim = Sim::new(cfg.sensors.clone(), pose);
        sim.edges = cfg.edges.clone();
        sim.walls = cfg.walls.clone();
        sim.obstacles = cfg.obstacles.clone();
        sim.ball = cfg.ball;
        let mut room = Room {
            sim,
            fell: false,
            falls: 0,
            edge_margin: f64::INFINITY,
            sensor_margin: f64::INFINITY,
            clearance: f64::INFINITY,
            down: false,
        };
        room.update(pose, miro_e::limits::JOINT_DEFAULT, 0.0);
        room
    }

    /// The body is at `pose` with the head at `joints`; the ball rolls on by `dt`. Returns true
    /// when the body has just gone over an edge (it falls: the caller stops it).
    pub fn update(&mut self, pose: Pose, joints: [f64; 4], dt: f64) -> bool {
        self.sim.pose = pose;
        self.sim.joints = joints;
        if let Some(b) = &mut self.sim.ball {
            b.x += b.vx * dt;
            b.y += b.vy * dt;
        }
        let centre = self.sim.centre_beyond();
        let sensor = self.sim.sensor_beyond().into_iter().fold(f64::NEG_INFINITY, f64::max);
        self.edge_margin = self.edge_margin.min(-centre);
        self.sensor_margin = self.sensor_margin.min(-sensor);
        self.clearance = self.clearance.min(self.sim.clearance());
        let falls = centre > 0.0 && !self.down;
        if falls {
            self.down = true;
            self.fell = true;
            self.falls += 1;
        }
        falls
    }

    /// The robot fell and has not been put back ([`Room::reset_margins`]): it cannot move.
    pub fn is_down(&self) -> bool {
        self.down
    }

    /// Starts a new run: the closest approaches are measured afresh, and a fallen robot put back
    /// on the table can fall again (`fell` itself stays true).
    pub fn reset_margins(&mut self) {
        self.edge_margin = f64::INFINITY;
        self.sensor_margin = f64::INFINITY;
        self.clearance = f64::INFINITY;
        self.down = false;
    }

    /// The cliff reading stamped `t` (robot time, seconds).
    pub fn cliff(&self, t: f64) -> CliffReading {
        self.sim.cliff(RosTime::from_secs(t))
    }

    /// The sonar reading stamped `t` (robot time, seconds).
    pub fn sonar(&self, t: f64) -> SonarReading {
        self.sim.sonar(RosTime::from_secs(t))
    }

    pub fn ball(&self) -> Option<Mover> {
        self.sim.ball
    }

    pub fn set_ball(&mut self, ball: Option<Mover>) {
        self.sim.ball = ball;
    }

    /// The ball as the vision node would report it, if a camera sees it.
    pub fn ball_percept<R: Rng + ?Sized>(&self, t: f64, rng: &mut R) -> Option<BallPercept> {
        self.sim.ball_percept(RosTime::from_secs(t), rng)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

    const TABLE: &str = "
edges:
  - {x: 1.0, y: 0, nx: 1, ny: 0}
  - {x: -1.0, y: 0, nx: -1, ny: 0}
walls:
  - {x0: -1, y0: 0.6, x1: 1, y1: 0.6}
ball: {x: 0.8, y: 0.0}
sounds:
  - {x: 0.0, y: 1.5, kind: noise, first: 1.0, every: 2.0}
";

    #[test]
    fn the_room_reads_from_config_and_senses_its_edges_walls_and_ball() {
        let cfg: RoomConfig = serde_yaml::from_str(TABLE).unwrap();
        cfg.validate("world").unwrap();
        let mut room = Room::new(&cfg, Pose { x: 0.0, y: 0.0, theta: 0.0 });
        assert!(room.cliff(0.0).left > 0.7, "on the table");
        assert!(room.sonar(0.0).range.is_infinite(), "nothing ahead");
        let b = room.ball_percept(0.0, &mut Xoshiro256PlusPlus::seed_from_u64(1)).unwrap();
        assert!((b.range_m.unwrap() - 0.7).abs() < 1e-9);
        // Facing the wall at 0.6 m: the sonar (0.1 m ahead) reads 0.5.
        room.update(Pose { x: 0.0, y: 0.0, theta: std::f64::consts::FRAC_PI_2 }, miro_e::limits::JOINT_DEFAULT, 0.02);
        assert!((room.sonar(0.0).range - 0.5).abs() < 1e-4);
        assert!((room.clearance - 0.6).abs() < 1e-9);
        // Cliff sensors over the edge, centre still on: no fall.
        assert!(!room.update(Pose { x: 0.92, y: 0.0, theta: 0.0 }, miro_e::limits::JOINT_DEFAULT, 0.02));
        assert_eq!(room.cliff(0.0).left, 0.0);
        assert!(room.sensor_margin < 0.0 && (room.edge_margin - 0.08).abs() < 1e-9);
        // Centre over: it falls, once, and stays down until put back.
        assert!(room.update(Pose { x: 1.01, y: 0.0, theta: 0.0 }, miro_e::limits::JOINT_DEFAULT, 0.02));
        assert!(!room.update(Pose { x: 1.02, y: 0.0, theta: 0.0 }, miro_e::limits::JOINT_DEFAULT, 0.02));
        assert!(room.fell && room.is_down() && room.falls == 1);
        room.reset_margins();
        room.update(Pose::default(), miro_e::limits::JOINT_DEFAULT, 0.02);
        assert!(!room.is_down() && room.fell && (room.edge_margin - 1.0).abs() < 1e-9);
    }

    #[test]
    fn sounds_start_on_their_schedule_and_bad_config_names_the_key() {
        let cfg: RoomConfig = serde_yaml::from_str(TABLE).unwrap();
        let s = &cfg.sounds[0];
        assert_eq!(s.starts_between(0.0, 1.0), Vec::<f64>::new());
        assert_eq!(s.starts_between(0.0, 5.1), vec![1.0, 3.0, 5.0]);
        assert_eq!(s.starts_between(3.0, 3.025), vec![3.0]);
        assert_eq!(s.starts_between(3.025, 4.9), Vec::<f64>::new());
        let once = SoundSource { every: 0.0, ..s.clone() };
        assert_eq!(once.starts_between(0.0, 100.0), vec![1.0]);
        let mut bad = cfg.clone();
        bad.sounds[0].duration = 5.0;
        assert_eq!(bad.validate("world").unwrap_err().key, "world.sounds[0].every");
        let mut bad = cfg.clone();
        bad.edges[0].nx = 0.0;
        assert_eq!(bad.validate("world").unwrap_err().key, "world.edges[0].nx");
        let mut bad = cfg;
        bad.walls[0].x1 = f64::NAN;
        assert_eq!(bad.validate("world").unwrap_err().key, "world.walls[0].x1");
        assert!(serde_yaml::from_str::<RoomConfig>("wals: []").is_err(), "unknown keys are refused");
        let e = serde_yaml::from_str::<SoundSource>("{x: 0, y: 0, kind: bang}").unwrap_err();
        assert!(e.to_string().contains("neither noise nor voice"), "{e}");
    }

    #[test]
    fn a_mock_world_with_nan_sensors_is_refused_regression() {
        // Found by miro_rl_store's hostile_configs (mock_world): the world's `sensors` section
        // checked five of its fields; a NaN cliff sensor position, joint rate, bearing or range noise
        // or face height was accepted, and made every cliff reading, joint or percept of the mock NaN.
        use miro_rl_core::config::from_yaml;
        for (key, text) in [
            ("world.sensors.cliff_sensors[0][0]", "sensors: {cliff_sensors: [[.nan, 0.035], [0.11, -0.035]]}"),
            ("world.sensors.cliff_sensors[1][1]", "sensors: {cliff_sensors: [[0.11, 0.035], [0.11, 7.0]]}"),
            ("world.sensors.joint_rate", "sensors: {joint_rate: .nan}"),
            ("world.sensors.joint_rate", "sensors: {joint_rate: 0}"),
            ("world.sensors.bearing_noise", "sensors: {bearing_noise: .inf}"),
            ("world.sensors.range_noise", "sensors: {range_noise: -1}"),
            ("world.sensors.face_height", "sensors: {face_height: .nan}"),
        ] {
            let e = from_yaml::<RoomConfig>(text, "world").unwrap_err();
            assert_eq!(e.key, key, "{text}: {e}");
        }
        assert!(from_yaml::<RoomConfig>("sensors: {joint_rate: 3.0, face_height: 0.8}", "world").is_ok());
    }
}
