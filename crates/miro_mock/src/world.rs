//! The mock robot's world, without ROS: a body that follows velocity commands on odometry, a
//! battery that drains while the robot moves and recovers at the dock, and scripted users
//! (personas) who arrive, touch the robot as they like what it does, end episodes and leave.

use std::collections::VecDeque;

use miro_rl_core::config::{check_range, ConfigError, Validate};
use miro_rl_core::engagement::{EngageAction, MotionState};
use miro_rl_core::persona::{Persona, SyntheticUser};
use rand::Rng;
use serde::{Deserialize, Serialize};

use miro_e::behaviour::{Behaviour, DockConfig, Pose};
use miro_e::limits::{clip_velocity, MAX_ANGULAR, MAX_LINEAR};

/// The mock's battery. Real MiRo-E: 6+ h active, 12+ h standby, 5 h to charge.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BatteryModel {
    pub full_voltage: f64,
    /// The voltage at which the robot is flat.
    pub empty_voltage: f64,
    /// Seconds from full to flat at full effort.
    pub run_time: f64,
    /// Share of the full-effort drain spent standing still.
    pub idle_fraction: f64,
    /// Seconds from flat to full at the dock.
    pub charge_time: f64,
    /// Standard deviation of the reading, volts.
    pub noise: f64,
    /// State of charge at start, 0..1.
    pub initial_charge: f64,
    /// Simulated battery seconds per real second: the mock can run the battery (and only the
    /// battery) faster than real time for long tests.
    pub time_scale: f64,
}

impl Default for BatteryModel {
    fn default() -> Self {
        BatteryModel {
            full_voltage: 5.4,
            empty_voltage: 4.0,
            run_time: 6.0 * 3600.0,
            idle_fraction: 0.5,
            charge_time: 5.0 * 3600.0,
            noise: 0.003,
            initial_charge: 1.0,
            time_scale: 1.0,
        }
    }
}

impl Validate for BatteryModel {
    fn validate(&self, p: &str) -> Result<(), ConfigError> {
        for (key, v) in [
            ("run_time", self.run_time),
            ("charge_time", self.charge_time),
            ("time_scale", self.time_scale),
            ("empty_voltage", self.empty_voltage),
        ] {
            check_range(p, key, v, 0.0, f64::MAX, true)?;
        }
        check_range(p, "full_voltage", self.full_voltage, self.empty_voltage, f64::MAX, true)?;
        check_range(p, "idle_fraction", self.idle_fraction, 0.0, 1.0, false)?;
        check_range(p, "initial_charge", self.initial_charge, 0.0, 1.0, false)?;
        check_range(p, "noise", self.noise, 0.0, f64::MAX, false)
    }
}

/// The robot's body and battery.
#[derive(Debug, Clone)]
pub struct Body {
    pub battery: BatteryModel,
    pub dock: DockConfig,
    pub pose: Pose,
    /// State of charge, 0..1.
    pub charge: f64,
    pub linear: f64,
    pub angular: f64,
    last_cmd: f64,
    /// Battery seconds simulated so far.
    pub battery_time: f64,
    /// Battery seconds spent flat.
    pub flat_time: f64,
    pub lowest_charge: f64,
    /// The robot asks for a charge (its behaviour is `docked`): only then does standing at the dock
    /// charge it. A robot that plays, or looks for a ball, standing on the dock does not charge.
    pub plugged: bool,
}

/// A velocity command holds this long (seconds) and then the robot stops.
pub const CMD_TIMEOUT: f64 = 0.5;

impl Body {
    pub fn new(battery: BatteryModel, dock: DockConfig, start: Pose) -> Self {
        let charge = battery.initial_charge;
        Body {
            battery,
            dock,
            pose: start,
            charge,
            linear: 0.0,
            angular: 0.0,
            last_cmd: f64::NEG_INFINITY,
            battery_time: 0.0,
            flat_time: 0.0,
            lowest_charge: charge,
            plugged: false,
        }
    }

    pub fn command(&mut self, linear: f64, angular: f64, now: f64) {
        let (v, w) = clip_velocity(linear, angular);
        self.linear = v;
        self.angular = w;
        self.last_cmd = now;
    }

    pub fn at_dock(&self) -> bool {
        self.dock.distance(&self.pose) <= self.dock.radius
    }

    pub fn is_flat(&self) -> bool {
        self.charge <= 0.0
    }

    /// Advances the body by `dt` real seconds.
    pub fn step(&mut self, now: f64, dt: f64) {
        if now - self.last_cmd > CMD_TIMEOUT || self.is_flat() {
            self.linear = 0.0;
            self.angular = 0.0;
        }
        self.pose.theta += self.angular * dt;
        self.pose.x += self.linear * self.pose.theta.cos() * dt;
        self.pose.y += self.linear * self.pose.theta.sin() * dt;
        let b = &self.battery;
        let bdt = dt * b.time_scale;
        self.battery_time += bdt;
        let moving = self.linear.abs() > 1e-3 || self.angular.abs() > 1e-3;
        if self.at_dock() && !moving && self.plugged {
            self.charge = (self.charge + bdt / b.charge_time).min(1.0);
        } else {
            let effort = 0.7 * self.linear.abs() / MAX_LINEAR + 0.3 * self.angular.abs() / MAX_ANGULAR;
            let drain = b.idle_fraction + (1.0 - b.idle_fraction) * effort.min(1.0);
            self.charge = (self.charge - bdt / b.run_time * drain).max(0.0);
        }
        if self.is_flat() {
            self.flat_time += bdt;
        }
        self.lowest_charge = self.lowest_charge.min(self.charge);
    }

    pub fn voltage<R: Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        let b = &self.battery;
        let noise = if b.noise > 0.0 {
            b.noise * (rng.gen::<f64>() + rng.gen::<f64>() + rng.gen::<f64>() - 1.5) * 2.0
        } else {
            0.0
        };
        b.empty_voltage + (b.full_voltage - b.empty_voltage) * self.charge + noise
    }
}

/// How the scripted users come and go.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct UserSchedule {
    /// Seconds between one person leaving and the next arriving.
    pub away_time: f64,
    /// Seconds a head or body pat lasts.
    pub pat_time: f64,
    /// Seconds the end-signal stroke takes.
    pub stroke_time: f64,
}

impl Default for UserSchedule {
    fn default() -> Self {
        UserSchedule { away_time: 3.0, pat_time: 0.3, stroke_time: 1.0 }
    }
}

impl Validate for UserSchedule {
    fn validate(&self, p: &str) -> Result<(), ConfigError> {
        check_range(p, "away_time", self.away_time, 0.0, 3600.0, false)?;
        check_range(p, "pat_time", self.pat_time, 0.0, 60.0, true)?;
        check_range(p, "stroke_time", self.stroke_time, 0.0, 60.0, true)
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Gesture {
    Head,
    Body,
    Stroke,
    Leave,
}

/// The scripted users: one persona at a time is present.
#[derive(Debug, Clone)]
pub struct Users {
    schedule: UserSchedule,
    users: Vec<SyntheticUser>,
    current: usize,
    present: bool,
    next_arrival: f64,
    last_seq: u64,
    motion: MotionState,
    /// The present user has decided to end the episode: the stroke and the leaving are queued,
    /// and actions the robot starts meanwhile get no reaction (and cannot cancel the stroke).
    ending: bool,
    gestures: VecDeque<(f64, Gesture)>,
    /// Actions each persona has seen, and how many it liked.
    pub seen: Vec<(u64, u64)>,
}

/// What the users do to the robot at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Touches {
    pub head: u16,
    pub body: u16,
}

impl Users {
    pub fn new(personas: Vec<Persona>, schedule: UserSchedule) -> Self {
        let n = personas.len();
        Users {
            next_arrival: schedule.away_time,
            schedule,
            users: personas.into_iter().map(SyntheticUser::new).collect(),
            current: 0,
            present: false,
            last_seq: 0,
            motion: MotionState::Inactive,
            ending: false,
            gestures: VecDeque::new(),
            seen: vec![(0, 0); n],
        }
    }

    /// The person in front of the robot, if any.
    pub fn present(&self) -> Option<&str> {
        self.present.then(|| self.users[self.current].persona.name.as_str())
    }

    /// The robot started action number `seq` (the bridge's motion-state report).
    pub fn observe<R: Rng + ?Sized>(&mut self, seq: u64, behaviour: Behaviour, now: f64, rng: &mut R) {
        if !self.present || seq == self.last_seq {
            return;
        }
        if self.ending {
            self.last_seq = seq;
            return;
        }
        let action = match behaviour {
            Behaviour::TrackBall => EngageAction::TrackBall,
            Behaviour::RespondToSound => EngageAction::RespondToSound,
            Behaviour::DetectFace => EngageAction::DetectFace,
            _ => return,
        };
        self.last_seq = seq;
        let user = &mut self.users[self.current];
        let liked = user.likes(self.motion, action);
        let r = user.react(self.motion, action, rng);
        let seen = &mut self.seen[self.current];
        seen.0 += 1;
        seen.1 += liked as u64;
        self.motion = action.motion();
        self.gestures.retain(|(_, g)| *g == Gesture::Leave);
        if r.body_pat {
            self.gestures.push_back((now + 0.2, Gesture::Body));
        }
        let feedback_done = match r.head_pat_after {
            Some(d) => {
                self.gestures.push_back((now + d, Gesture::Head));
                now + d + self.schedule.pat_time + 0.3
            }
            None => now + 1.0,
        };
        if r.end_after {
            self.ending = true;
            self.gestures.push_back((feedback_done, Gesture::Stroke));
            self.gestures.push_back((feedback_done + self.schedule.stroke_time + 0.6, Gesture::Leave));
        }
        self.gestures.make_contiguous().sort_by(|a, b| a.0.total_cmp(&b.0));
    }

    /// Advances the users to `now`; returns what they touch.
    pub fn tick<R: Rng + ?Sized>(&mut self, now: f64, rng: &mut R) -> Touches {
        if !self.present && now >= self.next_arrival && !self.users.is_empty() {
            self.present = true;
            self.ending = false;
            self.motion = MotionState::Inactive;
            self.users[self.current].begin_episode(rng);
        }
        let mut t = Touches::default();
        let s = &self.schedule;
        while let Some(&(start, g)) = self.gestures.front() {
            let end = start + if g == Gesture::Stroke { s.stroke_time } else { s.pat_time };
            if now < start {
                break;
            }
            if g == Gesture::Leave {
                self.gestures.clear();
                self.present = false;
                self.current = (self.current + 1) % self.users.len();
                self.next_arrival = now + s.away_time;
                break;
            }
            if now >= end {
                self.gestures.pop_front();
                continue;
            }
            match g {
                Gesture::Head => t.head |= 0x00F0,
                Gesture::Body => t.body |= 0b11 << 5,
                Gesture::Stroke => {
                    let k = (((now - start) / s.stroke_time) * 5.0).floor().clamp(0.0, 4.0) as u8;
                    t.body |= 1 << (9 + k);
                }
                Gesture::Leave => unreachable!(),
            }
            break;
        }
        t
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use miro_e::touch::{TouchConfig, TouchDecoder, TouchEvent};
    use miro_rl_core::time::WallTime;
    use rand::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

    #[test]
    fn battery_drains_moving_and_charges_docked() {
        let b = BatteryModel { run_time: 100.0, charge_time: 50.0, noise: 0.0, ..Default::default() };
        let mut body = Body::new(b, DockConfig::default(), Pose { x: 1.0, ..Default::default() });
        let mut t = 0.0;
        for _ in 0..500 {
            body.command(0.4, 0.0, t);
            body.step(t, 0.02);
            t += 0.02;
        }
        // 10 s at full effort from 100 s of run time: ~0.1 gone (a bit less: part is angular).
        assert!((body.charge - 0.91).abs() < 0.02, "{}", body.charge);
        body.pose = Pose::default();
        body.command(0.0, 0.0, t);
        // Standing on the dock without asking for a charge drains, as anywhere else.
        let before = body.charge;
        body.step(t, 0.02);
        t += 0.02;
        assert!(body.charge < before);
        body.plugged = true;
        for _ in 0..500 {
            body.step(t, 0.02);
            t += 0.02;
        }
        assert!(body.charge > 0.99);
        let v = body.voltage(&mut Xoshiro256PlusPlus::seed_from_u64(0));
        assert!((v - 5.4).abs() < 0.02);
    }

    #[test]
    fn a_command_times_out() {
        let mut body = Body::new(BatteryModel::default(), DockConfig::default(), Pose::default());
        body.command(0.2, 0.0, 0.0);
        body.step(0.1, 0.1);
        assert!(body.pose.x > 0.0);
        let x = body.pose.x;
        body.step(1.0, 0.1);
        assert_eq!(body.pose.x, x);
    }

    #[test]
    fn users_touch_as_their_persona_says() {
        let persona: Persona = serde_yaml::from_str(
            "name: alice\nlikes: {inactive: track_ball}\nhead_pat_probability: 1.0\nstray_pat_probability: 0.0\nbody_pat_probability: 0.0\nepisode_steps: [2, 2]\n",
        )
        .unwrap();
        let mut users = Users::new(vec![persona], UserSchedule::default());
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
        let mut dec = TouchDecoder::new(TouchConfig::default());
        let mut events = vec![];
        let mut t = 0.0;
        assert_eq!(users.present(), None);
        while t < 20.0 {
            if users.present().is_some() && t > 4.0 && t < 4.03 {
                users.observe(1, Behaviour::TrackBall, t, &mut rng);
            }
            if t > 8.0 && t < 8.03 {
                users.observe(2, Behaviour::DetectFace, t, &mut rng);
            }
            let touch = users.tick(t, &mut rng);
            events.extend(dec.head(touch.head, WallTime::from_secs(t)).unwrap());
            events.extend(dec.body(touch.body, WallTime::from_secs(t)).unwrap());
            t += 0.02;
        }
        assert_eq!(events, vec![TouchEvent::HeadPat, TouchEvent::EndSignal]);
        assert_eq!(users.seen, vec![(2, 1)]);
    }

    #[test]
    fn a_new_action_after_the_last_pat_does_not_cancel_the_end_signal() {
        // The learner closes a step on the head pat and starts the next action at once; the
        // user, who had decided to end after the pat, still strokes the back.
        let persona: Persona = serde_yaml::from_str(
            "name: alice\nlikes: {inactive: track_ball}\nhead_pat_probability: 1.0\nstray_pat_probability: 0.0\nbody_pat_probability: 0.0\nepisode_steps: [1, 1]\npat_delay: [0.5, 0.5]\n",
        )
        .unwrap();
        let mut users = Users::new(vec![persona], UserSchedule::default());
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
        let mut dec = TouchDecoder::new(TouchConfig::default());
        let (mut events, mut seq, mut t) = (vec![], 0, 0.0);
        while t < 12.0 {
            if users.present().is_some() && seq == 0 {
                seq = 1;
                users.observe(seq, Behaviour::TrackBall, t, &mut rng);
            }
            let touch = users.tick(t, &mut rng);
            let new = dec
                .head(touch.head, WallTime::from_secs(t))
                .unwrap()
                .into_iter()
                .chain(dec.body(touch.body, WallTime::from_secs(t)).unwrap());
            for e in new {
                if e == TouchEvent::HeadPat && seq == 1 {
                    seq = 2;
                    users.observe(seq, Behaviour::RespondToSound, t, &mut rng);
                }
                events.push(e);
            }
            t += 0.02;
        }
        assert_eq!(events, vec![TouchEvent::HeadPat, TouchEvent::EndSignal]);
        assert_eq!(users.seen, vec![(1, 1)]);
    }

    #[test]
    fn battery_config_errors_name_the_key() {
        assert_eq!(BatteryModel::default().validate("battery"), Ok(()));
        let cases = [
            (BatteryModel { run_time: 0.0, ..Default::default() }, "battery.run_time"),
            (BatteryModel { time_scale: f64::NAN, ..Default::default() }, "battery.time_scale"),
            (BatteryModel { full_voltage: 3.9, ..Default::default() }, "battery.full_voltage"),
            (BatteryModel { initial_charge: 1.5, ..Default::default() }, "battery.initial_charge"),
            (BatteryModel { noise: -0.1, ..Default::default() }, "battery.noise"),
        ];
        for (cfg, key) in cases {
            assert_eq!(cfg.validate("battery").unwrap_err().key, key, "{cfg:?}");
        }
        assert_eq!(UserSchedule::default().validate("users"), Ok(()));
        let bad = UserSchedule { pat_time: 0.0, ..Default::default() };
        assert_eq!(bad.validate("users").unwrap_err().key, "users.pat_time");
    }
}
