//! A tiny kinematic world for closing the controller's loop without a robot: the body
//! integrates cmd_vel, the head servos towards the commanded joints at a limited rate, and the
//! percepts and sensor readings are computed from where the ball, the person, the sound, the
//! table edges and the obstacles are relative to the body and the head. Used by the tests and
//! the benchmark; the mock can reuse it for cliff and sonar.
//!
//! Geometry (estimates, not MiRo-E drawings): cameras and sonar on the head, `camera_offset`
//! ahead of the wheel axis, looking along the head's yaw; two cliff sensors under the front of
//! the body at `cliff_sensors`.

use miro_rl_core::time::RosTime;
use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::behaviour::{Command, Pose};
use crate::limits::{clamp_joints, clip_velocity, JOINT_DEFAULT};
use crate::percept::{
    wrap, BallPercept, Camera, CameraAxis, CliffReading, FacePercept, JointReading, OdomReading, SonarReading,
    SoundPercept, SONAR_MAX,
};

/// A moving point: a ball on the floor or a person's face.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Mover {
    pub x: f64,
    pub y: f64,
    #[serde(default)]
    pub vx: f64,
    #[serde(default)]
    pub vy: f64,
}

impl Mover {
    pub fn at(x: f64, y: f64) -> Self {
        Mover { x, y, vx: 0.0, vy: 0.0 }
    }
}

/// A table edge: the floor ends on the line through `(x, y)`; beyond is where `(p - a) . n > 0`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Edge {
    pub x: f64,
    pub y: f64,
    pub nx: f64,
    pub ny: f64,
}

impl Edge {
    /// Signed distance of a point beyond the edge (negative: on the floor).
    pub fn beyond(&self, x: f64, y: f64) -> f64 {
        let n = self.nx.hypot(self.ny);
        ((x - self.x) * self.nx + (y - self.y) * self.ny) / n
    }
}

/// A round obstacle (a box, a chair leg) the sonar sees.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Obstacle {
    pub x: f64,
    pub y: f64,
    pub radius: f64,
}

/// A wall segment.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Wall {
    pub x0: f64,
    pub y0: f64,
    pub x1: f64,
    pub y1: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimConfig {
    /// Cameras and sonar this far ahead of the wheel axis, metres.
    pub camera_offset: f64,
    /// Cliff sensors in the body frame, metres.
    pub cliff_sensors: [(f64, f64); 2],
    /// The cliff reading over the floor, 0..1.
    pub floor_level: f32,
    /// The reading falls from floor to 0 over this width across an edge, metres.
    pub edge_blur: f64,
    /// The sonar's half cone, radians.
    pub sonar_half_angle: f64,
    /// Closest the sonar reads, metres.
    pub sonar_min: f64,
    /// Head servo speed, rad/s.
    pub joint_rate: f64,
    /// Standard deviation of percept bearings, radians, and of ball ranges, metres.
    pub bearing_noise: f64,
    pub range_noise: f64,
    /// Height of a face above the cameras, metres (for the face's elevation).
    pub face_height: f64,
}

impl Default for SimConfig {
    fn default() -> Self {
        SimConfig {
            camera_offset: 0.1,
            cliff_sensors: [(0.11, 0.035), (0.11, -0.035)],
            floor_level: 0.8,
            edge_blur: 0.01,
            sonar_half_angle: 0.26,
            sonar_min: 0.03,
            joint_rate: 3.0,
            bearing_noise: 0.0,
            range_noise: 0.0,
            face_height: 0.8,
        }
    }
}

/// The world.
#[derive(Debug, Clone, PartialEq)]
pub struct Sim {
    pub cfg: SimConfig,
    pub pose: Pose,
    /// The head's actual joints `[tilt, lift, yaw, pitch]`.
    pub joints: [f64; 4],
    pub linear: f64,
    pub angular: f64,
    pub ball: Option<Mover>,
    pub face: Option<Mover>,
    pub edges: Vec<Edge>,
    pub obstacles: Vec<Obstacle>,
    pub walls: Vec<Wall>,
}

fn gauss<R: Rng + ?Sized>(rng: &mut R, sd: f64) -> f64 {
    if sd <= 0.0 {
        return 0.0;
    }
    // Irwin-Hall: close enough to normal for test noise.
    let s: f64 = (0..12).map(|_| rng.gen::<f64>()).sum();
    (s - 6.0) * sd
}

impl Sim {
    pub fn new(cfg: SimConfig, pose: Pose) -> Self {
        Sim {
            cfg,
            pose,
            joints: JOINT_DEFAULT,
            linear: 0.0,
            angular: 0.0,
            ball: None,
            face: None,
            edges: vec![],
            obstacles: vec![],
            walls: vec![],
        }
    }

    /// Moves everything on by `dt` seconds under the frame `c`.
    pub fn step(&mut self, c: &Command, dt: f64) {
        let (v, w) = clip_velocity(c.linear, c.angular);
        self.linear = v;
        self.angular = w;
        // Midpoint integration of the unicycle.
        let mid = self.pose.theta + 0.5 * w * dt;
        self.pose.x += v * mid.cos() * dt;
        self.pose.y += v * mid.sin() * dt;
        self.pose.theta = wrap(self.pose.theta + w * dt);
        let target = clamp_joints(c.joints);
        let max = self.cfg.joint_rate * dt;
        for (j, t) in self.joints.iter_mut().zip(target) {
            *j += (t - *j).clamp(-max, max);
        }
        for m in [&mut self.ball, &mut self.face].into_iter().flatten() {
            m.x += m.vx * dt;
            m.y += m.vy * dt;
        }
    }

    /// Where the cameras and sonar are.
    pub fn camera_point(&self) -> (f64, f64) {
        let p = &self.pose;
        (p.x + self.cfg.camera_offset * p.theta.cos(), p.y + self.cfg.camera_offset * p.theta.sin())
    }

    /// The head's direction in the world frame.
    pub fn gaze(&self) -> f64 {
        wrap(self.pose.theta + self.joints[2])
    }

    /// Bearing of a point from the body axis (from the cameras), and its distance from them.
    pub fn bearing_to(&self, x: f64, y: f64) -> (f64, f64) {
        let (cx, cy) = self.camera_point();
        (wrap((y - cy).atan2(x - cx) - self.pose.theta), (x - cx).hypot(y - cy))
    }

    /// The camera that sees a point most centrally, and the bearing in its frame.
    fn camera_for(&self, x: f64, y: f64) -> Option<(Camera, f64, f64)> {
        let (b, r) = self.bearing_to(x, y);
        let head = wrap(b - self.joints[2]);
        [Camera::Left, Camera::Right]
            .into_iter()
            .map(|c| (c, wrap(head - c.offset()), r))
            .filter(|(_, cb, _)| cb.abs() < Camera::HALF_FOV_H)
            .min_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
    }

    /// The ball as the vision node would report it, if a camera sees it.
    pub fn ball_percept<R: Rng + ?Sized>(&self, t: RosTime, rng: &mut R) -> Option<BallPercept> {
        let b = self.ball?;
        let (camera, bearing, r) = self.camera_for(b.x, b.y)?;
        Some(BallPercept {
            camera,
            bearing: wrap(bearing + gauss(rng, self.cfg.bearing_noise)),
            elevation: -(0.3f64).atan2(r),
            range_m: Some((r + gauss(rng, self.cfg.range_noise)).max(0.01)),
            t,
        })
    }

    /// The person's face, if a camera sees it.
    pub fn face_percept<R: Rng + ?Sized>(&self, t: RosTime, rng: &mut R) -> Option<FacePercept> {
        let f = self.face?;
        let (camera, bearing, r) = self.camera_for(f.x, f.y)?;
        Some(FacePercept {
            camera,
            bearing: wrap(bearing + gauss(rng, self.cfg.bearing_noise)),
            elevation: self.cfg.face_height.atan2(r),
            size: (0.15 / r.max(0.15)).min(1.0),
            id: "alice".into(),
            t,
        })
    }

    /// A sound from `(x, y)` as the hearing node would report it: azimuth in the head frame.
    pub fn sound_from(&self, x: f64, y: f64, t: RosTime) -> SoundPercept {
        let (b, _) = self.bearing_to(x, y);
        SoundPercept { azimuth: wrap(b - self.joints[2]), confidence: 0.9, t }
    }

    /// How far the furthest-out cliff sensor is beyond an edge (negative: on the floor).
    pub fn sensor_beyond(&self) -> [f64; 2] {
        let p = &self.pose;
        let (s, c) = p.theta.sin_cos();
        self.cfg.cliff_sensors.map(|(fx, fy)| {
            let x = p.x + fx * c - fy * s;
            let y = p.y + fx * s + fy * c;
            self.edges.iter().map(|e| e.beyond(x, y)).fold(f64::NEG_INFINITY, f64::max)
        })
    }

    /// How far the body's centre is beyond an edge (negative: on the floor).
    pub fn centre_beyond(&self) -> f64 {
        self.edges.iter().map(|e| e.beyond(self.pose.x, self.pose.y)).fold(f64::NEG_INFINITY, f64::max)
    }

    pub fn cliff(&self, t: RosTime) -> CliffReading {
        let level = |d: f64| {
            let f = (0.5 - d / self.cfg.edge_blur).clamp(0.0, 1.0);
            self.cfg.floor_level * f as f32
        };
        let [l, r] = self.sensor_beyond();
        CliffReading { left: level(l), right: level(r), t }
    }

    /// Distance from the body's centre to the nearest obstacle or wall surface.
    pub fn clearance(&self) -> f64 {
        let (x, y) = (self.pose.x, self.pose.y);
        let o = self.obstacles.iter().map(|o| (x - o.x).hypot(y - o.y) - o.radius);
        let w = self.walls.iter().map(|w| segment_distance(x, y, w));
        o.chain(w).fold(f64::INFINITY, f64::min)
    }

    pub fn sonar(&self, t: RosTime) -> SonarReading {
        let (cx, cy) = self.camera_point();
        let n = 9;
        let mut best = f64::INFINITY;
        for i in 0..n {
            let a = self.gaze() + self.cfg.sonar_half_angle * (2.0 * i as f64 / (n - 1) as f64 - 1.0);
            let (dx, dy) = (a.cos(), a.sin());
            for o in &self.obstacles {
                if let Some(d) = ray_circle(cx, cy, dx, dy, o) {
                    best = best.min(d);
                }
            }
            for w in &self.walls {
                if let Some(d) = ray_segment(cx, cy, dx, dy, w) {
                    best = best.min(d);
                }
            }
        }
        let range = if best <= SONAR_MAX { best.max(self.cfg.sonar_min) as f32 } else { f32::INFINITY };
        SonarReading { range, t }
    }

    pub fn odom(&self, t: RosTime) -> OdomReading {
        OdomReading { x: self.pose.x, y: self.pose.y, theta: self.pose.theta, t }
    }

    pub fn joint_reading(&self, t: RosTime) -> JointReading {
        JointReading { lift: self.joints[1], yaw: self.joints[2], pitch: self.joints[3], t }
    }
}

fn ray_circle(x: f64, y: f64, dx: f64, dy: f64, o: &Obstacle) -> Option<f64> {
    let (fx, fy) = (x - o.x, y - o.y);
    let b = fx * dx + fy * dy;
    let c = fx * fx + fy * fy - o.radius * o.radius;
    let disc = b * b - c;
    if disc < 0.0 {
        return None;
    }
    let t = -b - disc.sqrt();
    if t >= 0.0 {
        Some(t)
    } else if c <= 0.0 {
        Some(0.0)
    } else {
        None
    }
}

fn ray_segment(x: f64, y: f64, dx: f64, dy: f64, w: &Wall) -> Option<f64> {
    let (ex, ey) = (w.x1 - w.x0, w.y1 - w.y0);
    let den = dx * ey - dy * ex;
    if den.abs() < 1e-12 {
        return None;
    }
    let (qx, qy) = (w.x0 - x, w.y0 - y);
    let t = (qx * ey - qy * ex) / den;
    let u = (qx * dy - qy * dx) / den;
    (t >= 0.0 && (0.0..=1.0).contains(&u)).then_some(t)
}

fn segment_distance(x: f64, y: f64, w: &Wall) -> f64 {
    let (ex, ey) = (w.x1 - w.x0, w.y1 - w.y0);
    let l2 = ex * ex + ey * ey;
    let u = if l2 > 0.0 { (((x - w.x0) * ex + (y - w.y0) * ey) / l2).clamp(0.0, 1.0) } else { 0.0 };
    (x - w.x0 - u * ex).hypot(y - w.y0 - u * ey)
}

#[cfg(test)]
mod tests {
    use super::*;

    const T0: RosTime = RosTime::from_secs(0.0);
    use rand::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

    #[test]
    fn percepts_and_readings_follow_the_geometry() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(0);
        let mut sim = Sim::new(SimConfig::default(), Pose::default());
        sim.ball = Some(Mover::at(1.1, 0.0));
        let b = sim.ball_percept(T0, &mut rng).unwrap();
        assert!((crate::percept::body_bearing(b.camera, b.bearing, 0.0)).abs() < 1e-12);
        assert!((b.range_m.unwrap() - 1.0).abs() < 1e-12);
        sim.ball = Some(Mover::at(-1.0, 0.0));
        assert_eq!(sim.ball_percept(T0, &mut rng), None, "behind: no camera sees it");
        let s = sim.sound_from(0.1, 1.0, T0);
        assert!((s.azimuth - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        sim.walls.push(Wall { x0: 0.6, y0: -1.0, x1: 0.6, y1: 1.0 });
        assert!((sim.sonar(T0).range - 0.5).abs() < 1e-6);
        sim.edges.push(Edge { x: 0.2, y: 0.0, nx: 1.0, ny: 0.0 });
        assert_eq!(sim.cliff(T0).left, 0.8);
        sim.pose.x = 0.09;
        assert!((sim.cliff(T0).left - 0.4).abs() < 1e-6, "half way down on the edge line");
        sim.pose.x = 0.1;
        assert_eq!(sim.cliff(T0).left, 0.0);
        assert!((sim.sensor_beyond()[0] - 0.01).abs() < 1e-12);
        assert!((sim.centre_beyond() + 0.1).abs() < 1e-12);
        // The world can be written in a config file.
        let e: Edge = serde_yaml::from_str("{x: 0.6, y: 0, nx: 1, ny: 0}").unwrap();
        assert!((e.beyond(0.7, 3.0) - 0.1).abs() < 1e-12);
        let c: SimConfig = serde_yaml::from_str("floor_level: 0.7\n").unwrap();
        assert_eq!((c.floor_level, c.camera_offset), (0.7, 0.1));
        assert!(serde_yaml::from_str::<Mover>("{x: 1, y: 2}").is_ok());
    }
}
