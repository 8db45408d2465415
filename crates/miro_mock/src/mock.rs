//! The whole mock, sans-IO: the body, the users and the room, with the controls the node takes
//! and one [`Frame`] of sensor readings per tick. The body, battery and users run on the node's
//! wall clock ([`WallTime`]: physics goes on while a simulated ROS clock stands still); the
//! sensor readings' times are ROS time ([`RosTime`], their stamps).

use miro_e::behaviour::{Behaviour, DockConfig, Pose};
use miro_e::limits::{clamp_joints, COSMETIC_LEN, ILLUM_LEN, JOINT_DEFAULT};
use miro_e::percept::{BallPercept, CliffReading, SonarReading};
use miro_e::sim::Mover;
use miro_hearing::RobotPose;
use miro_rl_core::persona::Persona;
use miro_rl_core::time::{RosTime, WallTime};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

use crate::controls::{check_len, Paused, Refusal};
use crate::mics::MicState;
use crate::room::{Room, RoomConfig};
use crate::world::{BatteryModel, Body, Touches, UserSchedule, Users};

/// `sensors/flags`: the platform is the simulator.
pub const FLAG_SIMULATOR: u32 = 1 << 15;
/// `sensors/flags`: the battery is low.
pub const FLAG_LOW_BATTERY: u32 = 1 << 21;
/// At or below this the battery is low (V).
pub const LOW_BATTERY_VOLTAGE: f64 = 4.6;

/// One tick's sensor readings, as MiRo-E publishes them.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// The body went over an edge this tick (it fell, and stops).
    pub fell: bool,
    pub pose: Pose,
    /// Forward m/s and turn rad/s (odometry's twist).
    pub linear: f64,
    pub angular: f64,
    /// Sensed joints: tilt, lift, yaw, pitch (rad).
    pub joints: [f64; 4],
    pub touches: Touches,
    /// The battery's reading (V, with its noise), its charge (0..1), and whether it charges.
    pub voltage: f64,
    pub charge: f64,
    pub charging: bool,
    pub flags: u32,
    pub cliff: CliffReading,
    pub sonar: SonarReading,
    /// When a ball percept was due: what the vision node would report (None: not in view).
    pub ball: Option<Option<BallPercept>>,
    /// Streams held back.
    pub paused: Paused,
    /// The persona in front of the robot.
    pub present: Option<String>,
    /// Where the world has the ball (x, y), if anywhere.
    pub world_ball: Option<[f32; 2]>,
}

/// The mock robot and the people round it.
pub struct Mock {
    pub body: Body,
    pub users: Users,
    pub room: Room,
    /// The head joints as last commanded (clamped to their ranges).
    pub joints: [f64; 4],
    pub paused: Paused,
    rng: Xoshiro256PlusPlus,
    refused: u64,
}

impl Mock {
    /// A mock from validated config, with its body at `start`.
    pub fn new(
        battery: BatteryModel,
        dock: DockConfig,
        start: Pose,
        personas: Vec<Persona>,
        schedule: UserSchedule,
        world: &RoomConfig,
        seed: u64,
    ) -> Self {
        Mock {
            body: Body::new(battery, dock, start),
            users: Users::new(personas, schedule),
            room: Room::new(world, start),
            joints: JOINT_DEFAULT,
            paused: Paused::default(),
            rng: Xoshiro256PlusPlus::seed_from_u64(seed),
            refused: 0,
        }
    }

    /// Inputs refused so far.
    pub fn refused(&self) -> u64 {
        self.refused
    }

    fn refuse<T>(&mut self, r: Result<T, Refusal>) -> Result<T, Refusal> {
        if r.is_err() {
            self.refused += 1;
        }
        r
    }

    /// `control/cmd_vel`: drive (clipped to MiRo-E's limits; a fallen body does not move).
    pub fn cmd_vel(&mut self, linear: f64, angular: f64, now: WallTime) {
        if !self.room.is_down() {
            self.body.command(linear, angular, now.secs());
        }
    }

    /// `control/kinematic_joints`: the head's tilt, lift, yaw and pitch (clamped to their ranges).
    pub fn control_joints(&mut self, position: &[f64]) -> Result<(), Refusal> {
        let r = check_len("kinematic_joints: position vector", position.len(), 4);
        if r.is_ok() {
            self.joints = clamp_joints([position[0], position[1], position[2], position[3]]);
        }
        self.refuse(r)
    }

    /// `control/cosmetic_joints`: checked only (the mock has no tail or eyelids to move).
    pub fn cosmetic(&mut self, len: usize) -> Result<(), Refusal> {
        let r = check_len("cosmetic_joints", len, COSMETIC_LEN);
        self.refuse(r)
    }

    /// `control/illum`: checked only.
    pub fn illum(&mut self, len: usize) -> Result<(), Refusal> {
        let r = check_len("illum", len, ILLUM_LEN);
        self.refuse(r)
    }

    /// `mock/teleport`: the body there, stopped, and the closest approaches measured afresh.
    pub fn teleport(&mut self, x: f64, y: f64, theta: f64, now: WallTime) -> Result<(), Refusal> {
        if !(x.is_finite() && y.is_finite() && theta.is_finite()) {
            return self.refuse(Err(Refusal::Teleport { x, y, theta }));
        }
        self.body.pose = Pose { x, y, theta };
        self.body.command(0.0, 0.0, now.secs());
        self.room.reset_margins();
        self.room.update(self.body.pose, self.joints, 0.0);
        Ok(())
    }

    /// `mock/set_ball`: `[x, y]` puts the ball there (at rest), `[]` takes it away.
    pub fn set_ball(&mut self, data: &[f32]) -> Result<(), Refusal> {
        match *data {
            [] => self.room.set_ball(None),
            [x, y] if x.is_finite() && y.is_finite() => self.room.set_ball(Some(Mover::at(x.into(), y.into()))),
            _ => return self.refuse(Err(Refusal::SetBall(data.to_vec()))),
        }
        Ok(())
    }

    /// `mock/pause`: the streams to hold back from now on.
    pub fn pause(&mut self, streams: &str) -> Result<Paused, Refusal> {
        let r = Paused::parse(streams);
        if let Ok(p) = r {
            self.paused = p;
        }
        self.refuse(r)
    }

    /// `motion_state`: what the robot does, as the users watch it (a docked robot is plugged in).
    pub fn motion_state(&mut self, behaviour: &str, action_seq: u64, now: WallTime) {
        if let Some(b) = Behaviour::from_label(behaviour) {
            self.body.plugged = b == Behaviour::Docked;
            self.users.observe(action_seq, b, now.secs(), &mut self.rng);
        }
    }

    /// One tick of `dt` s at wall time `now`: the body moves, the battery drains or charges, the
    /// users act; the readings are taken at ROS time `ros`, with a ball percept when `ball_due`.
    pub fn step(&mut self, now: WallTime, ros: RosTime, dt: f64, ball_due: bool) -> Frame {
        if self.room.is_down() {
            self.body.linear = 0.0;
            self.body.angular = 0.0;
        }
        self.body.step(now.secs(), dt);
        let fell = self.room.update(self.body.pose, self.joints, dt);
        let t = ros.secs();
        let cliff = self.room.cliff(t);
        let sonar = self.room.sonar(t);
        let ball = ball_due.then(|| self.room.ball_percept(t, &mut self.rng));
        let touches = self.users.tick(now.secs(), &mut self.rng);
        let body = &self.body;
        let voltage = body.voltage(&mut self.rng);
        let charging = body.at_dock() && body.plugged && body.linear == 0.0 && body.angular == 0.0 && body.charge < 1.0;
        let mut flags = FLAG_SIMULATOR;
        if voltage <= LOW_BATTERY_VOLTAGE {
            flags |= FLAG_LOW_BATTERY;
        }
        Frame {
            fell,
            pose: body.pose,
            linear: body.linear,
            angular: body.angular,
            joints: self.joints,
            touches,
            voltage,
            charge: body.charge,
            charging,
            flags,
            cliff,
            sonar,
            ball,
            paused: self.paused,
            present: self.users.present().map(str::to_string),
            world_ball: self.room.ball().map(|b| [b.x as f32, b.y as f32]),
        }
    }

    /// What the microphones hear from: the body's pose, speeds and head joints.
    pub fn mic_state(&self) -> MicState {
        let p = self.body.pose;
        MicState {
            pose: RobotPose { x: p.x, y: p.y, theta: p.theta, head_yaw: self.joints[2] },
            linear: self.body.linear,
            angular: self.body.angular,
            joints: self.joints,
        }
    }

    /// `mock/summary`: `key=value` pairs for the tests.
    pub fn summary(&self) -> String {
        let (b, r) = (&self.body, &self.room);
        let mut s = format!(
            "battery_hours={:.3} charge={:.4} lowest_charge={:.4} flat_seconds={:.1} at_dock={} x={:.3} y={:.3} \
             theta={:.4} head_yaw={:.4} fell={} falls={} edge_margin={:.4} sensor_margin={:.4} wall_clearance={:.4} \
             rejected_controls={}",
            b.battery_time / 3600.0,
            b.charge,
            b.lowest_charge,
            b.flat_time,
            b.at_dock(),
            b.pose.x,
            b.pose.y,
            b.pose.theta,
            self.joints[2],
            r.fell,
            r.falls,
            r.edge_margin,
            r.sensor_margin,
            r.clearance,
            self.refused
        );
        for (i, (seen, liked)) in self.users.seen.iter().enumerate() {
            s.push_str(&format!(" user{i}_actions={seen} user{i}_liked={liked}"));
        }
        s
    }
}

#[cfg(test)]
mod tests;
