//! How long an online step lasts: what a step means in the simulation, measured on the battery.
//!
//! In the simulation one play step drops the battery a level with `drain_probability`, so a
//! level lasts `1 / drain_probability` play steps on average and a run from the dock to depletion
//! takes as many steps as it would online only if an online play step lasts `drain_probability`
//! times the time a level lasts while playing. That time depends on the pack, the effort of play
//! and, on the mock, the battery's time scale, so it is measured: the time between two level
//! drops while the robot plays without a break. A level first seen part way (after a start, a
//! dock, a gap) gives a first estimate from the share of the level it took to drop out of it, if
//! that share is at least a quarter. Until then there is no step time, and a play step ends at the
//! next level change.

use super::super::VoltageMap;
use crate::time::RosTime;

/// Weight of a new measurement of a level's duration.
const WEIGHT: f64 = 0.25;

/// How the level being timed was entered.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Start {
    /// The robot dropped into it at this time.
    Drop(RosTime),
    /// First seen part way, at this time and (filtered) voltage.
    Partway(RosTime, f64),
}

/// Shortest share of a level that gives a first estimate of its duration.
const MIN_SHARE: f64 = 0.25;

/// Measures the time a level lasts while playing, and from it the duration of a step.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct StepClock {
    /// Seconds a level lasts while playing (a running mean), once measured.
    level_seconds: Option<f64>,
    /// The level being timed, and how it started.
    run: Option<(u8, Start)>,
    samples: u32,
}

impl StepClock {
    /// An observation at `now` (None: no clock) of the level and the (filtered) voltage, with
    /// `playing` true when the robot has been playing without a break since the last one (mode
    /// playing, the action play, no gap in the data).
    pub fn observe(&mut self, playing: bool, level: u8, voltage: f64, now: Option<RosTime>, map: &VoltageMap) {
        let Some(now) = now.filter(|t| t.secs().is_finite()) else {
            self.run = None;
            return;
        };
        if !playing {
            self.run = None;
            return;
        }
        match self.run {
            Some((l, _)) if l == level => {}
            Some((l, start)) if level + 1 == l => {
                let d = match start {
                    Start::Drop(t0) => Some(now - t0),
                    // A first estimate only: the share of the level left when first seen.
                    Start::Partway(t0, v0) if self.level_seconds.is_none() => {
                        let (lo, hi) = (map.upper_boundary(level), map.upper_boundary(l));
                        let share = lo.zip(hi).map(|(lo, hi)| (v0 - lo) / (hi - lo));
                        share.filter(|s| (MIN_SHARE..=1.0).contains(s)).map(|s| (now - t0) / s)
                    }
                    Start::Partway(..) => None,
                };
                if let Some(d) = d.filter(|d| d.is_finite() && *d > 0.0) {
                    self.level_seconds = Some(self.level_seconds.map_or(d, |m| m + WEIGHT * (d - m)));
                    self.samples += 1;
                }
                self.run = Some((level, Start::Drop(now)));
            }
            _ => self.run = Some((level, Start::Partway(now, voltage))),
        }
    }

    /// The playing run was broken (a gap in the data, the clock going back).
    pub fn interrupt(&mut self) {
        self.run = None;
    }

    /// Seconds a level lasts while playing, once measured.
    pub fn level_seconds(&self) -> Option<f64> {
        self.level_seconds
    }

    /// Level durations measured so far.
    pub fn samples(&self) -> u32 {
        self.samples
    }

    /// Seconds an online step lasts: `drain_probability` x the time a level lasts playing.
    pub fn step_seconds(&self, drain_probability: f64) -> Option<f64> {
        self.level_seconds.map(|l| l * drain_probability).filter(|s| s.is_finite() && *s > 0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn t(s: f64) -> Option<RosTime> {
        Some(RosTime::from_secs(s))
    }

    /// Observes at the middle of the level (4.5 V is in the middle of level 2's 4.4-4.6 V).
    fn see(c: &mut StepClock, playing: bool, level: u8, now: Option<RosTime>) {
        let m = VoltageMap::default();
        let v = if level == 0 { 4.1 } else { m.upper_boundary(level - 1).unwrap() + 0.1 };
        c.observe(playing, level, v, now, &m);
    }

    #[test]
    fn a_level_is_timed_between_two_drops_while_playing() {
        let mut c = StepClock::default();
        c.observe(true, 6, 5.39, t(0.0), &VoltageMap::default());
        c.observe(true, 5, 5.19, t(100.0), &VoltageMap::default()); // level 6 has no top: not timed
        assert_eq!(c.level_seconds(), None);
        see(&mut c, true, 5, t(150.0));
        see(&mut c, true, 4, t(1100.0));
        assert_eq!(c.level_seconds(), Some(1000.0));
        assert_eq!(c.step_seconds(0.2), Some(200.0));
        see(&mut c, true, 3, t(3100.0));
        assert_eq!(c.level_seconds(), Some(1250.0));
        assert_eq!(c.samples(), 2);
    }

    #[test]
    fn a_level_first_seen_part_way_gives_a_first_estimate() {
        let m = VoltageMap::default();
        let mut c = StepClock::default();
        // Seen at 4.5 V, half way through level 2 (4.4-4.6 V), out of it 300 s later: 600 s.
        c.observe(true, 2, 4.5, t(0.0), &m);
        c.observe(true, 1, 4.39, t(300.0), &m);
        assert_eq!(c.level_seconds(), Some(600.0));
        // A tenth of a level is too little to say.
        let mut c = StepClock::default();
        c.observe(true, 2, 4.42, t(0.0), &m);
        c.observe(true, 1, 4.39, t(30.0), &m);
        assert_eq!(c.level_seconds(), None);
        // Once measured, part-way levels are not used.
        let mut c = StepClock::default();
        c.observe(true, 3, 4.7, t(0.0), &m);
        c.observe(true, 2, 4.59, t(500.0), &m);
        c.interrupt();
        c.observe(true, 2, 4.5, t(600.0), &m);
        c.observe(true, 1, 4.39, t(610.0), &m);
        assert!((c.level_seconds().unwrap() - 1000.0).abs() < 1e-6 && c.samples() == 1, "{c:?}");
    }

    #[test]
    fn a_break_in_play_or_time_is_not_timed() {
        let mut c = StepClock::default();
        see(&mut c, true, 5, t(0.0));
        see(&mut c, true, 4, t(10.0));
        see(&mut c, false, 4, t(20.0)); // docking
        see(&mut c, true, 4, t(30.0));
        c.observe(true, 3, 4.79, t(40.0), &VoltageMap::default()); // 4 seen at its middle, 10 s: 20 s
        assert!((c.level_seconds().unwrap() - 20.0).abs() < 1e-6, "{c:?}");
        let mut c = StepClock::default();
        see(&mut c, true, 2, t(50.0));
        see(&mut c, true, 1, None);
        see(&mut c, true, 0, t(60.0));
        assert_eq!(c.level_seconds(), None);
        // A rise is no drop.
        see(&mut c, true, 1, t(70.0));
        see(&mut c, true, 2, t(80.0));
        assert_eq!(c.level_seconds(), None);
    }
}
