//! The controller and the world, stepped together, and what the tests share.

pub use std::f64::consts::PI;

pub use miro_e::behaviour::{Behaviour, Command, DockConfig, Pose};
pub use miro_e::controller::{
    Activity, Controller, ControllerConfig, Event, Failure, Input, Outcome, OutcomeResult, Success,
};
pub use miro_e::percept::wrap;
pub use miro_e::safety::{SafetyEvent, Stream};
pub use miro_e::sim::{Edge, Mover, Obstacle, Sim, SimConfig, Wall};
pub use miro_rl_core::engagement::MotionState;
pub use miro_rl_core::time::{RosTime, WallTime};
pub use rand::{Rng, SeedableRng};
pub use rand_xoshiro::Xoshiro256PlusPlus;

pub const DEG: f64 = PI / 180.0;

/// The controller and the world, stepped together.
pub struct Rig {
    pub ctl: Controller,
    pub sim: Sim,
    pub rng: Xoshiro256PlusPlus,
    pub t: f64,
    pub dt: f64,
    pub tick: u64,
    /// A camera percept every this many ticks.
    pub camera_every: u64,
    pub feed: [bool; 3],
    pub events: Vec<(f64, Event)>,
    pub last: Option<Command>,
    /// A broken cliff sensor that always reports floor (for the control experiment).
    pub blind_cliff: bool,
    /// Percepts reach the controller this long after they were taken (stamped when taken).
    pub latency: f64,
    /// Added to percept stamps: a percept on another clock than the readings.
    pub stamp_offset: f64,
    pub queue: Vec<(f64, Input)>,
}

impl Rig {
    pub fn new(cfg: ControllerConfig, pose: Pose) -> Self {
        Rig {
            ctl: Controller::new(cfg).unwrap(),
            sim: Sim::new(SimConfig::default(), pose),
            rng: Xoshiro256PlusPlus::seed_from_u64(7),
            t: 0.0,
            dt: 0.02,
            tick: 0,
            camera_every: 3,
            feed: [true; 3],
            events: vec![],
            last: None,
            blind_cliff: false,
            latency: 0.0,
            stamp_offset: 0.0,
            queue: vec![],
        }
    }

    /// The controller's wall clock now (the sim's clocks run together).
    pub fn now(&self) -> WallTime {
        WallTime::from_secs(self.t)
    }

    /// Robot time now: the stamp of what is sensed now.
    pub fn stamp(&self) -> RosTime {
        RosTime::from_secs(self.t)
    }

    pub fn handle(&mut self, input: Input) {
        let mut ev = vec![];
        self.ctl.handle(input, self.now(), &mut ev);
        self.events.extend(ev.into_iter().map(|e| (self.t, e)));
    }

    /// A percept taken now, delivered after `latency`.
    pub fn send(&mut self, i: Input) {
        if self.latency > 0.0 {
            self.queue.push((self.t + self.latency, i));
        } else {
            self.handle(i);
        }
    }

    /// A sound from `(x, y)` now (delivered after `latency`).
    pub fn sound(&mut self, x: f64, y: f64) {
        let s = self.sim.sound_from(x, y, self.stamp() + self.stamp_offset);
        self.send(Input::Sound(s));
    }

    pub fn set(&mut self, b: Behaviour) {
        self.handle(Input::SetBehaviour(b));
    }

    pub fn step(&mut self) -> Command {
        let t = self.stamp();
        if self.feed[Stream::Odometry as usize] {
            self.handle(Input::Odom(self.sim.odom(t)));
        }
        self.handle(Input::Joints(self.sim.joint_reading(t)));
        if self.feed[Stream::Cliff as usize] {
            let mut c = self.sim.cliff(t);
            if self.blind_cliff {
                (c.left, c.right) = (0.8, 0.8);
            }
            self.handle(Input::Cliff(c));
        }
        if self.feed[Stream::Sonar as usize] {
            self.handle(Input::Sonar(self.sim.sonar(t)));
        }
        if self.tick.is_multiple_of(self.camera_every) {
            let ts = t + self.stamp_offset;
            if let Some(b) = self.sim.ball_percept(ts, &mut self.rng) {
                self.send(Input::Ball(b));
            }
            if let Some(f) = self.sim.face_percept(ts, &mut self.rng) {
                self.send(Input::Face(f));
            }
        }
        let (due, later): (Vec<_>, Vec<_>) = self.queue.drain(..).partition(|(at, _)| *at <= self.t + 1e-9);
        self.queue = later;
        for (_, i) in due {
            self.handle(i);
        }
        self.handle(Input::Tick);
        let c = self.ctl.control(self.now());
        self.sim.step(&c, self.dt);
        self.t += self.dt;
        self.tick += 1;
        self.last = Some(c);
        c
    }

    pub fn run(&mut self, secs: f64, mut each: impl FnMut(&Rig, &Command)) {
        let end = self.t + secs;
        while self.t < end - 1e-9 {
            let c = self.step();
            each(self, &c);
        }
    }

    pub fn outcomes(&self) -> Vec<(f64, Outcome)> {
        self.events
            .iter()
            .filter_map(|(t, e)| match e {
                Event::Outcome(o) => Some((*t, *o)),
                _ => None,
            })
            .collect()
    }

    pub fn activities(&self) -> Vec<(f64, Activity, MotionState)> {
        self.events
            .iter()
            .filter_map(|(t, e)| match e {
                Event::Activity { activity, motion, .. } => Some((*t, *activity, *motion)),
                _ => None,
            })
            .collect()
    }

    pub fn ball_bearing_range(&self) -> (f64, f64) {
        let b = self.sim.ball.unwrap();
        self.sim.bearing_to(b.x, b.y)
    }
}

pub fn success(b: Behaviour, s: Success) -> Outcome {
    Outcome { behaviour: b, result: OutcomeResult::Success(s) }
}

pub fn failure(b: Behaviour, f: Failure) -> Outcome {
    Outcome { behaviour: b, result: OutcomeResult::Failure(f) }
}
