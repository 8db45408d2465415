//! The last word on every control frame: nothing the behaviours ask for reaches the wheels
//! unless it is safe. [`Safety::apply`] is what the [`crate::controller::Controller`] calls last.
//!
//! Rules (defaults in [`SafetyConfig`]):
//! - **Cliff**: when either cliff sensor reads below `cliff_threshold` (high means floor
//!   present), no forward motion: turning in place and backing off are still allowed.
//! - **Sonar**: forward speed is scaled down linearly from `sonar_slow` to zero at `sonar_stop`
//!   (as MiRo's demo does with 0.25 and 0.10 m). 0, +inf or beyond 1 m means nothing in range.
//! - **Stale streams**: no cliff, sonar or odometry reading for `stale_after` seconds (or none
//!   yet) stops the wheels entirely; [`SafetyEvent::Stale`] names the stream.
//! - **No ROS master**: once told the master answers ([`Safety::master`]), a master that has not
//!   answered for `master_timeout` seconds stops the wheels until it answers again (the robot's
//!   connections may still carry our frames, but nothing of the suite can recover meanwhile).
//!   Never told (a core without a master watch): no effect.
//! - Every frame is clipped to the robot's limits (`crate::limits`), NaN becoming the default.
//!
//! Freshness is measured on the caller's wall clock ([`WallTime`]: when a reading was handed
//! over), not on the readings' own stamps, which are robot time and may stand still (a paused
//! `/clock`) or come from another host.

mod types;

use miro_rl_core::time::{Clocked, WallTime};

use crate::behaviour::Command;
use crate::limits::{clamp_cosmetic, clamp_joints, clip_velocity};
use crate::percept::{BadInput, CliffReading, SonarReading};

pub use types::{Gate, SafetyConfig, SafetyEvent, Stream};

/// The safety layer: the latest cliff and sonar readings and when each stream last arrived.
#[derive(Debug, Clone)]
pub struct Safety {
    cfg: SafetyConfig,
    cliff: Option<CliffReading>,
    sonar: Option<SonarReading>,
    /// Arrival time (caller's clock) per stream, in [`Stream::ALL`] order.
    arrived: [Option<WallTime>; 3],
    /// What was last reported, per stream: stale or not.
    reported_stale: [bool; 3],
    reported_cliff: bool,
    reported_obstacle: bool,
    /// When the master last answered (caller's clock); `None`: no master watch.
    master_seen: Option<WallTime>,
    reported_master_lost: bool,
}

fn index(s: Stream) -> usize {
    s as usize
}

impl Safety {
    pub fn new(cfg: SafetyConfig) -> Self {
        Safety {
            cfg,
            cliff: None,
            sonar: None,
            arrived: [None; 3],
            reported_stale: [false; 3],
            reported_cliff: false,
            reported_obstacle: false,
            master_seen: None,
            reported_master_lost: false,
        }
    }

    pub fn config(&self) -> &SafetyConfig {
        &self.cfg
    }

    /// A cliff reading arrived at `now`. A bad one is refused and does not count as fresh.
    pub fn cliff(&mut self, r: CliffReading, now: WallTime) -> Result<(), BadInput> {
        r.check()?;
        self.cliff = Some(r);
        self.arrived[index(Stream::Cliff)] = Some(now);
        Ok(())
    }

    pub fn sonar(&mut self, r: SonarReading, now: WallTime) -> Result<(), BadInput> {
        r.check()?;
        self.sonar = Some(r);
        self.arrived[index(Stream::Sonar)] = Some(now);
        Ok(())
    }

    /// An odometry reading (already checked by the caller) arrived at `now`.
    pub fn odometry(&mut self, now: WallTime) {
        self.arrived[index(Stream::Odometry)] = Some(now);
    }

    /// The result of one poll of the ROS master at `now`: `true` when it answered.
    pub fn master(&mut self, answered: bool, now: WallTime) {
        if answered {
            self.master_seen = Some(now);
        } else if self.master_seen.is_none() {
            // Watched from now on: a master that never answers is lost after `master_timeout`.
            self.master_seen = Some(now);
        }
    }

    /// True when a watched master has not answered for `master_timeout`.
    pub fn master_lost(&self, now: WallTime) -> bool {
        self.master_seen.is_some_and(|t| now - t > self.cfg.master_timeout)
    }

    /// Seconds since the stream's last reading, `None` if it never sent one.
    pub fn age(&self, s: Stream, now: WallTime) -> Option<f64> {
        self.arrived[index(s)].map(|t| now - t)
    }

    pub fn is_stale(&self, s: Stream, now: WallTime) -> bool {
        !self.age(s, now).is_some_and(|a| a <= self.cfg.stale_after)
    }

    /// Which streams are stale now.
    pub fn stale(&self, now: WallTime) -> impl Iterator<Item = Stream> + '_ {
        Stream::ALL.into_iter().filter(move |s| self.is_stale(*s, now))
    }

    /// The sonar's range to something in front, if it sees anything.
    fn obstacle(&self) -> Option<f64> {
        let s = self.sonar?;
        if self.cfg.zero_means_near && s.range == 0.0 {
            return Some(0.0);
        }
        s.obstacle()
    }

    fn cliff_blocked(&self) -> bool {
        let th = self.cfg.cliff_threshold as f32;
        self.cliff.is_some_and(|c| c.left < th || c.right < th)
    }

    /// What may move now.
    pub fn gate(&self, now: WallTime) -> Gate {
        let wheels = self.stale(now).next().is_none() && !self.master_lost(now);
        let cliff = self.cliff_blocked();
        let obstacle = self.obstacle();
        let sonar_scale = match obstacle {
            Some(r) => ((r - self.cfg.sonar_stop) / (self.cfg.sonar_slow - self.cfg.sonar_stop)).clamp(0.0, 1.0),
            None => 1.0,
        };
        let forward = if !wheels || cliff { 0.0 } else { sonar_scale };
        Gate { wheels, forward, cliff, obstacle }
    }

    /// Reports what changed since the last call: streams going stale or coming back, cliff and
    /// obstacle stops starting and ending.
    pub fn update(&mut self, now: WallTime, out: &mut Vec<SafetyEvent>) {
        for s in Stream::ALL {
            let stale = self.is_stale(s, now);
            if stale != self.reported_stale[index(s)] {
                self.reported_stale[index(s)] = stale;
                out.push(if stale {
                    SafetyEvent::Stale { stream: s, age: self.age(s, now) }
                } else {
                    SafetyEvent::Recovered { stream: s }
                });
            }
        }
        let cliff = self.cliff_blocked();
        if cliff != self.reported_cliff {
            self.reported_cliff = cliff;
            out.push(match self.cliff {
                Some(c) if cliff => SafetyEvent::Cliff { left: c.left, right: c.right },
                _ => SafetyEvent::CliffCleared,
            });
        }
        let lost = self.master_lost(now);
        if lost != self.reported_master_lost {
            self.reported_master_lost = lost;
            out.push(match self.master_seen {
                Some(t) if lost => SafetyEvent::MasterLost { age: now - t },
                _ => SafetyEvent::MasterBack,
            });
        }
        let obstacle = self.obstacle().filter(|r| *r <= self.cfg.sonar_stop);
        if obstacle.is_some() != self.reported_obstacle {
            self.reported_obstacle = obstacle.is_some();
            out.push(match obstacle {
                Some(range) => SafetyEvent::Obstacle { range },
                None => SafetyEvent::ObstacleCleared,
            });
        }
    }

    /// The next time a stream goes stale if nothing arrives.
    pub fn deadline(&self) -> Option<WallTime> {
        let master = self.master_seen.filter(|_| !self.reported_master_lost).map(|t| t + self.cfg.master_timeout);
        self.arrived.iter().flatten().map(|t| *t + self.cfg.stale_after).chain(master).reduce(WallTime::earliest)
    }

    /// The frame that may be sent: within the limits, wheels stopped when a stream is stale,
    /// forward speed gated by the cliff sensors and scaled by the sonar.
    pub fn apply(&self, c: Command, now: WallTime) -> Command {
        let (mut linear, mut angular) = clip_velocity(c.linear, c.angular);
        let gate = self.gate(now);
        if !gate.wheels {
            linear = 0.0;
            angular = 0.0;
        } else if linear > 0.0 {
            linear *= gate.forward;
        }
        Command {
            linear,
            angular,
            joints: clamp_joints(c.joints),
            cosmetic: clamp_cosmetic(c.cosmetic),
            illum: c.illum,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::limits::{COSMETIC_DEFAULT, JOINT_DEFAULT, JOINT_MAX, MAX_ANGULAR, MAX_LINEAR};
    use miro_rl_core::config::Validate;
    use miro_rl_core::time::RosTime;

    fn w(t: f64) -> WallTime {
        WallTime::from_secs(t)
    }

    fn r(t: f64) -> RosTime {
        RosTime::from_secs(t)
    }

    fn frame(linear: f64, angular: f64) -> Command {
        Command { linear, angular, joints: JOINT_DEFAULT, cosmetic: COSMETIC_DEFAULT, illum: [0; 6] }
    }

    fn fed(now: f64, cliff: f32, sonar: f32) -> Safety {
        let mut s = Safety::new(SafetyConfig::default());
        s.cliff(CliffReading { left: cliff, right: 0.9, t: r(now) }, w(now)).unwrap();
        s.sonar(SonarReading { range: sonar, t: r(now) }, w(now)).unwrap();
        s.odometry(w(now));
        s
    }

    #[test]
    fn missing_streams_stop_the_wheels_and_say_which() {
        let mut s = Safety::new(SafetyConfig::default());
        assert_eq!(s.apply(frame(0.3, 1.0), w(0.0)), frame(0.0, 0.0));
        let mut ev = vec![];
        s.update(w(0.0), &mut ev);
        let stale: Vec<_> = ev
            .iter()
            .map(|e| match e {
                SafetyEvent::Stale { stream, age: None } => *stream,
                other => panic!("{other:?}"),
            })
            .collect();
        assert_eq!(stale, Stream::ALL.to_vec());
        ev.clear();
        s.update(w(0.1), &mut ev);
        assert!(ev.is_empty(), "reported once: {ev:?}");
    }

    #[test]
    fn a_stream_going_quiet_stops_the_wheels_after_stale_after() {
        for quiet in Stream::ALL {
            let mut s = fed(0.0, 0.9, f32::INFINITY);
            let mut ev = vec![];
            s.update(w(0.0), &mut ev);
            assert!(ev.is_empty(), "{ev:?}");
            for i in 1..=24 {
                let t = f64::from(i) * 0.02;
                if quiet != Stream::Cliff {
                    s.cliff(CliffReading { left: 0.9, right: 0.9, t: r(t) }, w(t)).unwrap();
                }
                if quiet != Stream::Sonar {
                    s.sonar(SonarReading { range: f32::INFINITY, t: r(t) }, w(t)).unwrap();
                }
                if quiet != Stream::Odometry {
                    s.odometry(w(t));
                }
                assert_eq!(s.apply(frame(0.2, 0.5), w(t)).linear, 0.2, "{quiet:?} at {t}");
            }
            assert_eq!(s.deadline(), Some(w(0.5)));
            let later = 0.5 + 1e-6;
            assert_eq!(s.apply(frame(0.2, 0.5), w(later)), frame(0.0, 0.0), "{quiet:?}");
            s.update(w(later), &mut ev);
            assert_eq!(ev, vec![SafetyEvent::Stale { stream: quiet, age: Some(later) }]);
            ev.clear();
            match quiet {
                Stream::Cliff => s.cliff(CliffReading { left: 0.9, right: 0.9, t: r(later) }, w(later)).unwrap(),
                Stream::Sonar => s.sonar(SonarReading { range: 0.0, t: r(later) }, w(later)).unwrap(),
                Stream::Odometry => s.odometry(w(later)),
            }
            s.update(w(later), &mut ev);
            assert_eq!(ev, vec![SafetyEvent::Recovered { stream: quiet }]);
        }
    }

    #[test]
    fn a_cliff_blocks_forward_motion_only() {
        let mut s = fed(0.0, 0.3, f32::INFINITY);
        assert_eq!(s.apply(frame(0.3, 1.0), w(0.0)), frame(0.0, 1.0));
        assert_eq!(s.apply(frame(-0.1, 1.0), w(0.0)), frame(-0.1, 1.0));
        let mut ev = vec![];
        s.update(w(0.0), &mut ev);
        assert_eq!(ev, vec![SafetyEvent::Cliff { left: 0.3, right: 0.9 }]);
        s.cliff(CliffReading { left: 0.41, right: 0.5, t: r(0.0) }, w(0.0)).unwrap();
        assert_eq!(s.apply(frame(0.3, 0.0), w(0.0)).linear, 0.3);
        ev.clear();
        s.update(w(0.0), &mut ev);
        assert_eq!(ev, vec![SafetyEvent::CliffCleared]);
        // A bad reading is refused and does not refresh the stream.
        assert!(s.cliff(CliffReading { left: f32::NAN, right: 0.5, t: r(0.4) }, w(0.4)).is_err());
        assert_eq!(s.age(Stream::Cliff, w(0.4)), Some(0.4));
    }

    #[test]
    fn the_sonar_slows_and_stops_forward_motion() {
        let cases = [(0.5, 0.4), (0.25, 0.4), (0.175, 0.2), (0.10, 0.0), (0.05, 0.0), (0.0, 0.4), (2.0, 0.4)];
        for (range, want) in cases {
            let s = fed(0.0, 0.9, range);
            let got = s.apply(frame(0.4, 0.0), w(0.0)).linear;
            assert!((got - want).abs() < 1e-6, "range {range}: {got} not {want}");
            assert_eq!(s.apply(frame(-0.2, 0.3), w(0.0)), frame(-0.2, 0.3), "backing is never slowed");
        }
        let mut near = Safety::new(SafetyConfig { zero_means_near: true, ..Default::default() });
        near.cliff(CliffReading { left: 0.9, right: 0.9, t: r(0.0) }, w(0.0)).unwrap();
        near.sonar(SonarReading { range: 0.0, t: r(0.0) }, w(0.0)).unwrap();
        near.odometry(w(0.0));
        assert_eq!(near.apply(frame(0.4, 0.0), w(0.0)).linear, 0.0, "0 as too close: stop");
        let mut s = fed(0.0, 0.9, 0.08);
        let mut ev = vec![];
        s.update(w(0.0), &mut ev);
        assert!(matches!(ev[..], [SafetyEvent::Obstacle { range }] if (range - 0.08).abs() < 1e-6), "{ev:?}");
    }

    #[test]
    fn frames_are_clipped_to_the_limits() {
        let s = fed(0.0, 0.9, f32::INFINITY);
        let c = s.apply(
            Command {
                linear: 9.0,
                angular: f64::NAN,
                joints: [0.0, 9.0, f64::NAN, 0.0],
                cosmetic: [2.0, -1.0, 0.5, 0.5, 0.5, f64::INFINITY],
                illum: [1; 6],
            },
            w(0.0),
        );
        assert_eq!(c.linear, MAX_LINEAR);
        assert_eq!(c.angular, 0.0);
        assert!(c.angular.abs() <= MAX_ANGULAR);
        assert_eq!(c.joints[1], JOINT_MAX[1]);
        assert_eq!(c.joints[2], JOINT_DEFAULT[2]);
        assert_eq!(c.cosmetic, [1.0, 0.0, 0.5, 0.5, 0.5, COSMETIC_DEFAULT[5]]);
    }

    #[test]
    fn a_master_that_stops_answering_stops_the_wheels_until_it_answers() {
        let mut s = fed(0.0, 0.9, 0.0);
        let mut out = Vec::new();
        // Unwatched: no effect.
        assert!(s.gate(w(0.2)).wheels);
        s.master(true, w(0.0));
        for i in 1..=4 {
            let t = f64::from(i) * 0.5;
            s.cliff(CliffReading { left: 0.9, right: 0.9, t: r(t) }, w(t)).unwrap();
            s.sonar(SonarReading { range: 0.0, t: r(t) }, w(t)).unwrap();
            s.odometry(w(t));
            s.master(false, w(t));
            s.update(w(t), &mut out);
            assert_eq!(s.gate(w(t)).wheels, t <= 1.5, "at {t}");
        }
        assert_eq!(out, vec![SafetyEvent::MasterLost { age: 2.0 }]);
        assert_eq!(s.apply(frame(0.3, 1.0), w(2.0)), frame(0.0, 0.0));
        assert_eq!(s.deadline(), Some(w(2.5)));
        out.clear();
        s.master(true, w(2.1));
        s.update(w(2.1), &mut out);
        assert_eq!(out, vec![SafetyEvent::MasterBack]);
        assert!(s.gate(w(2.1)).wheels);
        // A watch whose first poll fails: lost after master_timeout.
        let mut s = fed(0.0, 0.9, 0.0);
        s.master(false, w(0.0));
        assert!(s.gate(w(0.1)).wheels);
        assert!(s.master_lost(w(1.6)));
    }

    #[test]
    fn config_is_validated() {
        assert!(SafetyConfig::default().validate("safety").is_ok());
        let bad = SafetyConfig { sonar_slow: 0.05, ..Default::default() };
        assert_eq!(bad.validate("safety").unwrap_err().key, "safety.sonar_slow");
        let bad = SafetyConfig { master_timeout: -1.0, ..Default::default() };
        assert_eq!(bad.validate("safety").unwrap_err().key, "safety.master_timeout");
        let bad = SafetyConfig { stale_after: f64::NAN, ..Default::default() };
        assert_eq!(bad.validate("safety").unwrap_err().key, "safety.stale_after");
        let c: SafetyConfig = serde_yaml::from_str("stale_after: 0.3\n").unwrap();
        assert_eq!(c.stale_after, 0.3);
        assert_eq!(c.sonar_stop, 0.10);
        assert!(serde_yaml::from_str::<SafetyConfig>("stale: 1\n").is_err());
    }
}
