//! The hearing node's whole logic, sans-IO: what arrives on MiRo-E's topics (mics blocks,
//! odometry, the sensed joints) goes in with its arrival time, what the node publishes comes out
//! (sounds, the mean levels at the node's rate, refusals to warn about).
//!
//! - Mics blocks carry no stamp: [`BlockClock`] places them on a continuous ROS-time timeline.
//! - [`MotorState`] tells from odometry and the joints whether the robot's own motors run; a
//!   change goes to the [`Hearing`] as [`Input::Motors`], the head's yaw as [`Input::HeadYaw`].
//!   They are placed by their arrival too: one timeline for everything the hearing is told.
//! - The per-block levels are averaged over `level_every` blocks into one [`LevelReport`].

use std::fmt;

use miro_rl_core::time::RosTime;

use crate::clock::BlockClock;
use crate::config::HearingConfig;
use crate::geometry::{BLOCK_SECONDS, CHANNELS};
use crate::hearing::{Event, Hearing, Input, Refusal, Sound, Stats};
use crate::motors::{MotorRefusal, MotorState, MotorThresholds};

/// What arrives, with its arrival time in ROS time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum EarInput<'a> {
    /// One `sensors/mics` message: 4 x 500 samples, channel-major L, R, C, T.
    Mics(&'a [i16]),
    /// `sensors/odom`'s twist: forward m/s, turn rad/s.
    Odometry { linear: f64, angular: f64 },
    /// `sensors/kinematic_joints`' positions: tilt, lift, yaw, pitch (rad).
    Joints(&'a [f64]),
}

/// The microphones' levels, the mean over the blocks since the last report.
#[derive(Debug, Clone, PartialEq)]
pub struct LevelReport {
    /// The end of the last block in it.
    pub t: RosTime,
    /// Mean |x| per channel (L, R, C, T), fraction of full scale.
    pub mean_abs: [f64; CHANNELS],
    /// RMS of the background the onsets are measured against, fraction of full scale.
    pub background: f64,
    /// Whether the robot's own motors run.
    pub motors: bool,
    pub stats: Stats,
}

/// An input refused (the node warns, throttled).
#[derive(Debug, Clone, PartialEq)]
pub enum EarRefusal {
    Mics(Refusal),
    Motors(MotorRefusal),
}

impl fmt::Display for EarRefusal {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            EarRefusal::Mics(r) => write!(f, "mics input: {r}"),
            EarRefusal::Motors(r) => write!(f, "{r}"),
        }
    }
}

/// What the node publishes.
#[derive(Debug, Clone, PartialEq)]
pub enum Heard {
    Sound(Sound),
    Level(LevelReport),
    Refused(EarRefusal),
}

/// The hearing node's state. Feed it every input with its arrival time.
pub struct Ears {
    hearing: Hearing,
    clock: BlockClock,
    motors: MotorState,
    events: Vec<Event>,
    level_sum: [f64; CHANNELS],
    level_blocks: u32,
    level_every: u32,
}

impl Ears {
    /// `hearing` and `motors` validated, `max_jitter` (s) and `level_rate` (Hz) positive.
    pub fn new(hearing: HearingConfig, motors: MotorThresholds, max_jitter: f64, level_rate: f64) -> Self {
        Ears {
            hearing: Hearing::new(hearing),
            clock: BlockClock::new(max_jitter),
            motors: MotorState::new(motors),
            events: Vec::new(),
            level_sum: [0.0; CHANNELS],
            level_blocks: 0,
            level_every: ((1.0 / BLOCK_SECONDS / level_rate).round() as u32).max(1),
        }
    }

    /// Blocks per level report (40 blocks a second over the level rate, at least 1).
    pub fn level_every(&self) -> u32 {
        self.level_every
    }

    /// The rate the levels come at, Hz.
    pub fn level_hz(&self) -> f64 {
        1.0 / BLOCK_SECONDS / f64::from(self.level_every)
    }

    pub fn hearing(&self) -> &Hearing {
        &self.hearing
    }

    pub fn stats(&self) -> Stats {
        self.hearing.stats()
    }

    /// Handles one input that arrived at `arrival`; what to publish goes to `out`.
    pub fn handle(&mut self, input: EarInput<'_>, arrival: RosTime, out: &mut Vec<Heard>) {
        match input {
            EarInput::Mics(samples) => {
                let now = self.clock.place(arrival);
                self.hearing.handle(Input::Mics(samples), now, &mut self.events);
                self.flush(now, out);
            }
            EarInput::Odometry { linear, angular } => match self.motors.odometry(linear, angular) {
                Ok(changed) => self.tell_motors(changed, arrival, out),
                Err(e) => out.push(Heard::Refused(EarRefusal::Motors(e))),
            },
            EarInput::Joints(positions) => match self.motors.joints(positions, arrival) {
                Ok(changed) => {
                    if let Some(yaw) = self.motors.head_yaw() {
                        self.hearing.handle(Input::HeadYaw(yaw), arrival, &mut self.events);
                    }
                    self.tell_motors(changed, arrival, out);
                }
                Err(e) => out.push(Heard::Refused(EarRefusal::Motors(e))),
            },
        }
    }

    fn tell_motors(&mut self, changed: Option<crate::Motors>, now: RosTime, out: &mut Vec<Heard>) {
        if let Some(m) = changed {
            self.hearing.handle(Input::Motors(m), now, &mut self.events);
        }
        self.flush(now, out);
    }

    /// Turns the hearing's events into what the node publishes.
    fn flush(&mut self, now: RosTime, out: &mut Vec<Heard>) {
        for e in self.events.drain(..) {
            match e {
                Event::Sound(s) => out.push(Heard::Sound(s)),
                Event::Level { mean_abs, .. } => {
                    for (sum, v) in self.level_sum.iter_mut().zip(mean_abs) {
                        *sum += v;
                    }
                    self.level_blocks += 1;
                    if self.level_blocks >= self.level_every {
                        let n = f64::from(self.level_blocks);
                        out.push(Heard::Level(LevelReport {
                            t: now,
                            mean_abs: self.level_sum.map(|s| s / n),
                            background: self.hearing.background().sqrt(),
                            motors: self.motors.motors().any(),
                            stats: self.hearing.stats(),
                        }));
                        self.level_sum = [0.0; CHANNELS];
                        self.level_blocks = 0;
                    }
                }
                Event::Refused { reason, .. } => out.push(Heard::Refused(EarRefusal::Mics(reason))),
            }
        }
    }
}
