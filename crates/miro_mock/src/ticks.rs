//! The mock's sensor ticks: every tick carries MiRo-E's 50 Hz sensors; the slower streams
//! (`person`, the `ball` percepts, `mock/summary`) come every so many ticks.

/// What a tick carries besides the sensors.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Due {
    pub person: bool,
    pub ball: bool,
    pub summary: bool,
}

/// Counts ticks at `rate` Hz and says which slower streams each carries.
#[derive(Debug, Clone)]
pub struct Ticks {
    tick: u64,
    person_every: u64,
    ball_every: u64,
    summary_every: u64,
}

/// Ticks between two of a stream at `rate` (ticks per second) wanting `hz`: at least 1.
fn every(rate: f64, hz: f64) -> u64 {
    (rate / hz).round().max(1.0) as u64
}

impl Ticks {
    /// Ticks at `rate` Hz, persons at `person_rate`, ball percepts at `ball_rate` and the
    /// summary once a second (all positive, the rates at most `rate`: the node's params are
    /// validated so).
    pub fn new(rate: f64, person_rate: f64, ball_rate: f64) -> Self {
        Ticks {
            tick: 0,
            person_every: every(rate, person_rate),
            ball_every: every(rate, ball_rate),
            summary_every: every(rate, 1.0),
        }
    }

    /// The next tick.
    pub fn tick(&mut self) -> Due {
        self.tick += 1;
        Due {
            person: self.tick.is_multiple_of(self.person_every),
            ball: self.tick.is_multiple_of(self.ball_every),
            summary: self.tick.is_multiple_of(self.summary_every),
        }
    }

    /// Ticks so far.
    pub fn count(&self) -> u64 {
        self.tick
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn count(t: &mut Ticks, n: usize) -> (usize, usize, usize) {
        let (mut p, mut b, mut s) = (0, 0, 0);
        for _ in 0..n {
            let d = t.tick();
            p += usize::from(d.person);
            b += usize::from(d.ball);
            s += usize::from(d.summary);
        }
        (p, b, s)
    }

    #[test]
    fn slower_streams_come_at_their_rates() {
        // The defaults: 50 Hz sensors, persons at 5 Hz, ball at 15 Hz (every 3rd tick: 16.7 Hz).
        let mut t = Ticks::new(50.0, 5.0, 15.0);
        assert_eq!(count(&mut t, 500), (50, 166, 10));
        assert_eq!(t.count(), 500);
    }

    #[test]
    fn the_first_tick_carries_only_what_is_due_every_tick() {
        let mut t = Ticks::new(50.0, 50.0, 5.0);
        assert_eq!(t.tick(), Due { person: true, ball: false, summary: false });
        let mut t = Ticks::new(1.0, 1.0, 1.0);
        assert_eq!(t.tick(), Due { person: true, ball: true, summary: true });
    }

    #[test]
    fn a_rate_above_the_tick_rate_is_every_tick() {
        // Validated params never ask for it; the arithmetic still gives every tick, not none.
        let mut t = Ticks::new(10.0, 100.0, 10.0);
        assert_eq!(count(&mut t, 10), (10, 10, 1));
    }
}
