//! How long an online step lasts: what a step means in the simulation, measured on the battery.
//!
//! In the simulation one play step drops the battery a level with `drain_probability`, so a
//! level lasts `1 / drain_probability` play steps on average and a run from the dock to depletion
//! takes as many steps as it would online only if an online play step lasts `drain_probability`
//! times the time a level lasts while playing. That time depends on the pack, the effort of play
//! and, on the mock, the battery's time scale, so it is measured: the time between two level
//! drops while the robot plays without a break. Until a first level has been measured there is no
//! step time, and a play step ends at the next level change.

use crate::time::RosTime;

/// Weight of a new measurement of a level's duration.
const WEIGHT: f64 = 0.25;

/// Measures the time a level lasts while playing, and from it the duration of a step.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct StepClock {
    /// Seconds a level lasts while playing (a running mean), once measured.
    level_seconds: Option<f64>,
    /// The level being timed, and when the robot dropped into it (None: it was first seen part
    /// way through, so its duration cannot be measured).
    run: Option<(u8, Option<RosTime>)>,
    samples: u32,
}

impl StepClock {
    /// An observation at `now` (None: no clock) of the level, with `playing` true when the robot
    /// has been playing without a break since the last one (mode playing, the action play, no
    /// gap in the data).
    pub fn observe(&mut self, playing: bool, level: u8, now: Option<RosTime>) {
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
                if let Some(d) = start.map(|t0| now - t0).filter(|d| d.is_finite() && *d > 0.0) {
                    self.level_seconds = Some(self.level_seconds.map_or(d, |m| m + WEIGHT * (d - m)));
                    self.samples += 1;
                }
                self.run = Some((level, Some(now)));
            }
            _ => self.run = Some((level, None)),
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

    #[test]
    fn a_level_is_timed_between_two_drops_while_playing() {
        let mut c = StepClock::default();
        c.observe(true, 6, t(0.0));
        c.observe(true, 5, t(100.0)); // 6 was seen part way: not timed
        assert_eq!(c.level_seconds(), None);
        c.observe(true, 5, t(150.0));
        c.observe(true, 4, t(1100.0));
        assert_eq!(c.level_seconds(), Some(1000.0));
        assert_eq!(c.step_seconds(0.2), Some(200.0));
        c.observe(true, 3, t(3100.0));
        assert_eq!(c.level_seconds(), Some(1250.0));
        assert_eq!(c.samples(), 2);
    }

    #[test]
    fn a_break_in_play_or_time_is_not_timed() {
        let mut c = StepClock::default();
        c.observe(true, 5, t(0.0));
        c.observe(true, 4, t(10.0));
        c.observe(false, 4, t(20.0)); // docking
        c.observe(true, 4, t(30.0));
        c.observe(true, 3, t(40.0));
        assert_eq!(c.level_seconds(), None);
        c.interrupt();
        c.observe(true, 2, t(50.0));
        c.observe(true, 1, None);
        c.observe(true, 0, t(60.0));
        assert_eq!(c.level_seconds(), None);
        // A rise is no drop.
        c.observe(true, 1, t(70.0));
        c.observe(true, 2, t(80.0));
        assert_eq!(c.level_seconds(), None);
    }
}
