//! The blocks' timeline. MiRo-E's `sensors/mics` messages carry no stamp, and their arrival
//! jitters by milliseconds: [`BlockClock`] places each block on a continuous timeline of ROS
//! time, so the hearing sees a stream of 25 ms blocks one after another, and a break where the
//! stream really broke.

use miro_rl_core::time::RosTime;

use crate::geometry::BLOCK_SECONDS;

/// Places mics blocks in ROS time by their arrival.
///
/// - The first block ends at its arrival.
/// - A block that arrives within `max_jitter` of 25 ms after the previous block's end is the
///   next 25 ms of audio: it ends exactly 25 ms after the previous one (jitter is smoothed away).
/// - So is a block that arrives at or before the previous block's end (several blocks delivered
///   at once from a queue follow one another).
/// - Any other (a gap: lost messages, a stall, a restart of the robot's stream) re-synchronises
///   the timeline: the block ends at its arrival, and the hearing sees the gap.
#[derive(Debug, Clone)]
pub struct BlockClock {
    max_jitter: f64,
    last: Option<RosTime>,
}

impl BlockClock {
    /// A timeline that tolerates `max_jitter` seconds of arrival jitter (the hearing node's
    /// `~max_jitter`, validated positive).
    pub fn new(max_jitter: f64) -> Self {
        BlockClock { max_jitter, last: None }
    }

    /// The end time of a block that arrived at `arrival` (see the type's rules).
    pub fn place(&mut self, arrival: RosTime) -> RosTime {
        let t = match self.last {
            Some(last) => {
                let next = last + BLOCK_SECONDS;
                if (arrival - next).abs() <= self.max_jitter || arrival <= last {
                    next
                } else {
                    arrival
                }
            }
            None => arrival,
        };
        self.last = Some(t);
        t
    }

    /// The end time of the last block placed.
    pub fn last(&self) -> Option<RosTime> {
        self.last
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn t(secs: f64) -> RosTime {
        RosTime::from_secs(secs)
    }

    fn near(a: RosTime, b: f64) -> bool {
        (a.secs() - b).abs() < 1e-9
    }

    #[test]
    fn the_first_block_ends_at_its_arrival() {
        let mut c = BlockClock::new(0.1);
        assert_eq!(c.last(), None);
        assert_eq!(c.place(t(10.0)), t(10.0));
        assert_eq!(c.last(), Some(t(10.0)));
    }

    #[test]
    fn an_on_time_block_is_the_next_25_ms() {
        let mut c = BlockClock::new(0.1);
        c.place(t(10.0));
        assert!(near(c.place(t(10.025)), 10.025));
        assert!(near(c.place(t(10.05)), 10.05));
    }

    #[test]
    fn jittered_arrivals_make_a_continuous_timeline() {
        let mut c = BlockClock::new(0.1);
        c.place(t(10.0));
        // Arrivals 25 ms apart +- a few ms: exactly 25 ms apart on the timeline.
        for (k, a) in [10.031, 10.047, 10.079, 10.098, 10.130].iter().enumerate() {
            let placed = c.place(t(*a));
            assert!(near(placed, 10.0 + 0.025 * (k + 1) as f64), "{k}: {placed}");
        }
    }

    #[test]
    fn jitter_up_to_the_bound_is_absorbed_and_beyond_it_resynchronises() {
        // Late by just under max_jitter: still the next block.
        let mut c = BlockClock::new(0.05);
        c.place(t(1.0));
        assert!(near(c.place(t(1.0 + 0.025 + 0.049)), 1.025));
        // Late by more than max_jitter (measured from where the block was due): placed at arrival.
        let mut c = BlockClock::new(0.05);
        c.place(t(1.0));
        assert!(near(c.place(t(1.0 + 0.025 + 0.051)), 1.076));
    }

    #[test]
    fn blocks_that_arrive_at_once_follow_one_another() {
        let mut c = BlockClock::new(0.1);
        c.place(t(5.0));
        let t1 = c.place(t(5.2)); // a gap of 175 ms over the due time: re-synchronised
        assert!(near(t1, 5.2));
        // Queued blocks delivered together: each 25 ms after the last, never at the same time.
        let t2 = c.place(t(5.2));
        let t3 = c.place(t(5.2));
        assert!(near(t2, 5.225) && near(t3, 5.25), "{t2} {t3}");
    }

    #[test]
    fn a_gap_resynchronises_the_timeline() {
        let mut c = BlockClock::new(0.1);
        c.place(t(1.0));
        c.place(t(1.025));
        // Half a second of nothing: the next block is placed at its arrival (the hearing sees the gap).
        assert_eq!(c.place(t(1.6)), t(1.6));
        assert!(near(c.place(t(1.626)), 1.625));
    }

    #[test]
    fn an_early_block_within_the_jitter_is_the_next_and_beyond_it_resynchronises() {
        // With 10 ms of jitter allowed: a block 15 ms after the last (10 ms early) is the next
        // 25 ms; one 5 ms after the last (20 ms early, but after the last block's end) starts
        // the timeline afresh at its arrival.
        let mut c = BlockClock::new(0.01);
        c.place(t(2.0));
        assert!(near(c.place(t(2.015)), 2.025));
        let mut c = BlockClock::new(0.01);
        c.place(t(2.0));
        assert!(near(c.place(t(2.005)), 2.005));
    }

    #[test]
    fn the_timeline_never_goes_backwards() {
        let mut c = BlockClock::new(0.1);
        let mut prev = c.place(t(100.0));
        // Arrivals that jump back (a clock set back, a replay restarted): never before the last.
        for a in [99.0, 100.01, 50.0, 100.2, 100.2, 0.0] {
            let placed = c.place(t(a));
            assert!(placed > prev, "{a}: {placed} after {prev}");
            prev = placed;
        }
    }
}
