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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::BLOCK_LEN;
    use crate::synth::{level_for_snr, RobotPose, Source, Synth, SynthConfig};
    use crate::MicArray;

    fn t(secs: f64) -> RosTime {
        RosTime::from_secs(secs)
    }

    fn ears(level_rate: f64) -> Ears {
        Ears::new(HearingConfig::default(), MotorThresholds::default(), 0.1, level_rate)
    }

    fn levels(out: &[Heard]) -> Vec<&LevelReport> {
        out.iter().filter_map(|h| if let Heard::Level(l) = h { Some(l) } else { None }).collect()
    }

    #[test]
    fn levels_are_the_mean_over_level_every_blocks() {
        let mut e = ears(10.0);
        assert_eq!(e.level_every(), 4);
        assert!((e.level_hz() - 10.0).abs() < 1e-9);
        assert_eq!(ears(40.0).level_every(), 1);
        assert_eq!(ears(0.5).level_every(), 80);
        let mut out = Vec::new();
        // Four blocks of constant |x| 1000, 2000, 3000, 4000 on every channel: one report, mean 2500.
        for (k, v) in [1000i16, 2000, 3000, 4000].iter().enumerate() {
            let block: Vec<i16> = (0..BLOCK_LEN).map(|i| if i % 2 == 0 { *v } else { -*v }).collect();
            e.handle(EarInput::Mics(&block), t(100.0 + 0.025 * k as f64), &mut out);
            assert_eq!(levels(&out).len(), usize::from(k == 3), "after block {k}");
        }
        let l = levels(&out)[0];
        assert!(l.mean_abs.iter().all(|m| (m - 2500.0 / 32768.0).abs() < 1e-9), "{:?}", l.mean_abs);
        assert!((l.t.secs() - 100.075).abs() < 1e-9, "stamped with the last block's end: {}", l.t);
        assert_eq!(l.stats.blocks, 4);
        assert!(!l.motors);
    }

    #[test]
    fn blocks_are_placed_on_the_block_clock() {
        let mut e = ears(40.0);
        let mut out = Vec::new();
        let quiet = vec![0i16; BLOCK_LEN];
        // Jittered arrivals, then two at once: the levels' stamps are 25 ms apart.
        for a in [5.0, 5.031, 5.047, 5.047] {
            e.handle(EarInput::Mics(&quiet), t(a), &mut out);
        }
        let stamps: Vec<f64> = levels(&out).iter().map(|l| l.t.secs()).collect();
        assert_eq!(stamps.len(), 4);
        for (k, s) in stamps.iter().enumerate() {
            assert!((s - (5.0 + 0.025 * k as f64)).abs() < 1e-9, "{stamps:?}");
        }
    }

    #[test]
    fn motor_feedback_reaches_the_hearing_and_the_levels() {
        let mut e = ears(40.0);
        let mut out = Vec::new();
        let quiet = vec![0i16; BLOCK_LEN];
        e.handle(EarInput::Odometry { linear: 0.2, angular: 0.0 }, t(1.0), &mut out);
        e.handle(EarInput::Mics(&quiet), t(1.0), &mut out);
        assert!(levels(&out).last().unwrap().motors);
        e.handle(EarInput::Odometry { linear: 0.0, angular: 0.0 }, t(1.01), &mut out);
        e.handle(EarInput::Joints(&[0.0, 0.1, 0.3, 0.2]), t(1.02), &mut out);
        assert_eq!(e.motors.head_yaw(), Some(0.3));
        e.handle(EarInput::Mics(&quiet), t(1.025), &mut out);
        assert!(!levels(&out).last().unwrap().motors);
        // The head turning: 0.1 rad in 20 ms.
        e.handle(EarInput::Joints(&[0.0, 0.1, 0.4, 0.2]), t(1.04), &mut out);
        e.handle(EarInput::Mics(&quiet), t(1.05), &mut out);
        assert!(levels(&out).last().unwrap().motors);
        assert!(out.iter().all(|h| !matches!(h, Heard::Refused(_))), "{out:?}");
    }

    #[test]
    fn bad_input_is_refused_with_its_reason() {
        let mut e = ears(10.0);
        let mut out = Vec::new();
        e.handle(EarInput::Mics(&[0i16; 10]), t(1.0), &mut out);
        e.handle(EarInput::Odometry { linear: f64::NAN, angular: 0.0 }, t(1.0), &mut out);
        e.handle(EarInput::Joints(&[0.0; 2]), t(1.0), &mut out);
        let r: Vec<String> =
            out.iter().filter_map(|h| if let Heard::Refused(r) = h { Some(r.to_string()) } else { None }).collect();
        assert_eq!(r.len(), 3, "{r:?}");
        assert!(r[0].starts_with("mics input: ") && r[0].contains("10"), "{}", r[0]);
        assert!(r[1].contains("odometry") && r[2].contains("kinematic_joints"), "{r:?}");
        assert_eq!(e.stats().refused, 1, "the hearing counts the refused block");
    }

    #[test]
    fn a_clap_is_a_sound_stamped_with_its_onset_in_ros_time() {
        let noise = 60.0;
        let mut synth = Synth::new(SynthConfig { noise_rms: noise, ..SynthConfig::default() }, 3);
        let pose = RobotPose::default();
        let h = MicArray::miro_e().ear_height();
        let clap = Source::noise_burst(pose.point_at(0.5, 1.5, h), 1.0, 0.15, level_for_snr(20.0, noise, 1.5), 11);
        let mut e = ears(10.0);
        let mut out = Vec::new();
        let start = 1_700_000_000.0;
        while synth.time() < 2.0 {
            let b = synth.block(std::slice::from_ref(&clap), &pose);
            e.handle(EarInput::Mics(&b), t(start + synth.now()), &mut out);
        }
        let sounds: Vec<&Sound> =
            out.iter().filter_map(|h| if let Heard::Sound(s) = h { Some(s) } else { None }).collect();
        assert_eq!(sounds.len(), 1, "{sounds:?}");
        let onset = sounds[0].t - t(start);
        assert!(onset > 1.0 && onset < 1.03, "onset at {onset} s for a clap at 1.0 s");
        assert!((sounds[0].azimuth - 0.5).abs() < 0.2, "{:?}", sounds[0]);
    }
}
