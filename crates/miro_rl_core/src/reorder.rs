//! Inputs from several topics, handed on in the order of their stamps, merged with the
//! learner's own deadlines.
//!
//! Each topic arrives on a subscriber thread of its own, so two messages published a millisecond
//! apart on two topics can reach a node in either order, and in a different order on every run
//! (and in a `rosbag play` of the run). A node that must decide the same way every time keeps
//! its inputs in a [`Reorder`] and takes an input only once ROS time has passed its stamp by a
//! `window` (the *watermark* is `now - window`): by then every input stamped earlier has arrived,
//! as long as none took longer than `window` on the way (in a replay: on the way to the
//! recorder and again from the player). Inputs are taken in the order (stamp, topic rank,
//! arrival): the rank breaks ties between topics the same way every time, and arrival keeps one
//! topic's own order (one connection, one order).
//!
//! [`Reorder::next`] merges the inputs with the learner's next deadline (a step timing out, an
//! input going stale): a deadline is handed on as [`Next::Tick`] just after it
//! ([`TICK_AFTER`]), in stamp order with the inputs, so what the learner decides depends only on
//! the stamps, never on when the node's loop happened to wake.
//!
//! An input that comes in stamped before the last one taken is *late*: it is taken next, with
//! its own stamp and flagged ([`Next::Input::late`]), and counted. The learner decides what a
//! late input still means (a late head pat rewards no later action); its own clock never goes
//! back.
//!
//! Pure logic: no ROS, no clock.

use std::cmp::Ordering;
use std::collections::BTreeMap;

use crate::time::{Clocked, RosTime};

/// How long after a deadline it is handed on as a tick (learners' deadlines are strict:
/// they act once `now > deadline`).
pub const TICK_AFTER: f64 = 1e-3;

#[derive(Debug, Clone, Copy)]
struct Key {
    t: RosTime,
    rank: u8,
    seq: u64,
}

impl PartialEq for Key {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}

impl Eq for Key {}

impl PartialOrd for Key {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Key {
    fn cmp(&self, other: &Self) -> Ordering {
        let (a, b) = (self.t.secs(), other.t.secs());
        a.total_cmp(&b).then(self.rank.cmp(&other.rank)).then(self.seq.cmp(&other.seq))
    }
}

/// What a [`Reorder`] hands on next.
#[derive(Debug, Clone, PartialEq)]
pub enum Next<I> {
    /// An input, at its own stamp; `late`: it came in stamped before an input already taken.
    Input { at: RosTime, input: I, late: bool },
    /// The learner's deadline has passed: act at `at` (the deadline plus [`TICK_AFTER`]).
    Tick { at: RosTime },
}

/// A stamp-ordered buffer of inputs, merged with the learner's deadlines (see the module docs).
#[derive(Debug)]
pub struct Reorder<I> {
    pending: BTreeMap<Key, (I, bool)>,
    window: f64,
    seq: u64,
    /// Stamp of the last input or tick taken.
    taken: Option<RosTime>,
    /// The last tick handed on (a deadline that did not move is not ticked twice).
    ticked: Option<RosTime>,
    late: u64,
}

impl<I> Reorder<I> {
    /// A buffer that holds inputs for `window` seconds (the caller validates it: finite, >= 0).
    pub fn new(window: f64) -> Self {
        Reorder { pending: BTreeMap::new(), window, seq: 0, taken: None, ticked: None, late: 0 }
    }

    pub fn window(&self) -> f64 {
        self.window
    }

    /// An input stamped `t` from the topic of rank `rank`. A non-finite stamp is refused (the
    /// node's stamp guard never gives one); an input stamped before the last one taken is late.
    pub fn push(&mut self, t: RosTime, rank: u8, input: I) {
        if !t.secs().is_finite() {
            return;
        }
        let late = self.taken.is_some_and(|taken| t < taken);
        if late {
            self.late += 1;
        }
        self.seq += 1;
        self.pending.insert(Key { t, rank, seq: self.seq }, (input, late));
    }

    /// The stamp of the next input (late ones first: they are due at once).
    pub fn next_stamp(&self) -> Option<RosTime> {
        self.pending.keys().next().map(|k| k.t)
    }

    fn tick_at(&self, deadline: Option<RosTime>) -> Option<RosTime> {
        let at = deadline? + TICK_AFTER;
        (at.secs().is_finite() && self.ticked != Some(at)).then_some(at)
    }

    /// When the caller should next look (ROS time): the next input's stamp or the tick of
    /// `deadline`, whichever is first, plus the window.
    pub fn next_due(&self, deadline: Option<RosTime>) -> Option<RosTime> {
        let first = match (self.next_stamp(), self.tick_at(deadline)) {
            (Some(a), Some(b)) => Some(a.earliest(b)),
            (a, b) => a.or(b),
        };
        first.map(|t| t + self.window)
    }

    /// The next input or tick at or before `watermark`, in time order: a tick for `deadline`
    /// (the learner's next deadline, asked again after every input) comes before an input
    /// stamped later than the tick, an input stamped at or before it first. A late input is
    /// taken at once.
    pub fn next(&mut self, watermark: RosTime, deadline: Option<RosTime>) -> Option<Next<I>> {
        let tick = self.tick_at(deadline).filter(|t| *t <= watermark);
        let input = self.pending.keys().next().copied().filter(|k| k.t <= watermark || self.is_late(k));
        match (tick, input) {
            (Some(at), k) if k.is_none_or(|k| at < k.t && !self.is_late(&k)) => {
                self.ticked = Some(at);
                self.taken = Some(self.taken.map_or(at, |t| if at > t { at } else { t }));
                Some(Next::Tick { at })
            }
            (_, Some(k)) => self.take(k),
            _ => None,
        }
    }

    fn is_late(&self, k: &Key) -> bool {
        self.pending.get(k).is_some_and(|(_, late)| *late)
    }

    fn take(&mut self, k: Key) -> Option<Next<I>> {
        let (input, late) = self.pending.remove(&k)?;
        if !late {
            self.taken = Some(self.taken.map_or(k.t, |t| if k.t > t { k.t } else { t }));
        }
        Some(Next::Input { at: k.t, input, late })
    }

    /// Shutting down: the next input whatever its stamp, with the ticks that fall before it
    /// (none after the last input: nothing more is due).
    pub fn next_flush(&mut self, deadline: Option<RosTime>) -> Option<Next<I>> {
        let last = self.pending.keys().next_back()?.t;
        let watermark = self.taken.map_or(last, |t| if last > t { last } else { t });
        self.next(watermark, deadline)
    }

    pub fn len(&self) -> usize {
        self.pending.len()
    }

    pub fn is_empty(&self) -> bool {
        self.pending.is_empty()
    }

    /// Inputs that came in stamped before one already taken.
    pub fn late(&self) -> u64 {
        self.late
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn t(s: f64) -> RosTime {
        RosTime::from_secs(s)
    }

    /// Everything up to `watermark`, deadlines `deadline` ticked (the same deadline every time).
    fn drain(r: &mut Reorder<&'static str>, watermark: f64, deadline: Option<f64>) -> Vec<(f64, &'static str)> {
        std::iter::from_fn(|| r.next(t(watermark), deadline.map(t)))
            .map(|n| match n {
                Next::Input { at, input, .. } => (at.secs(), input),
                Next::Tick { at } => (at.secs(), "tick"),
            })
            .collect()
    }

    #[test]
    fn takes_inputs_in_stamp_order_once_the_watermark_passes_them() {
        let mut r = Reorder::new(0.2);
        r.push(t(10.05), 1, "touch");
        r.push(t(10.0), 0, "person");
        r.push(t(10.1), 0, "person2");
        assert_eq!(r.next_due(None), Some(t(10.0 + 0.2)));
        assert!(drain(&mut r, 9.99, None).is_empty());
        assert_eq!(drain(&mut r, 10.06, None), vec![(10.0, "person"), (10.05, "touch")]);
        assert_eq!(drain(&mut r, 11.0, None), vec![(10.1, "person2")]);
        assert!(r.is_empty());
        assert_eq!(r.late(), 0);
    }

    #[test]
    fn the_arrival_order_across_topics_does_not_matter() {
        let inputs = [(5.0, 1, "a"), (5.0, 0, "b"), (4.0, 2, "c"), (5.0, 0, "d"), (6.0, 1, "e")];
        let mut orders = vec![];
        // Every rotation of the arrival order, same-topic order kept (b before d).
        for shift in 0..inputs.len() {
            let mut r = Reorder::new(1.0);
            let mut v = inputs.to_vec();
            v.rotate_left(shift);
            let (b, d) = (v.iter().position(|x| x.2 == "b").unwrap(), v.iter().position(|x| x.2 == "d").unwrap());
            if b > d {
                v.swap(b, d);
            }
            for (s, rank, x) in v {
                r.push(t(s), rank, x);
            }
            orders.push(drain(&mut r, 100.0, Some(4.5)));
        }
        assert!(orders.iter().all(|o| o == &orders[0]), "{orders:?}");
        let names: Vec<_> = orders[0].iter().map(|x| x.1).collect();
        assert_eq!(names, ["c", "tick", "b", "d", "a", "e"]);
    }

    #[test]
    fn a_deadline_is_ticked_once_just_after_it_in_stamp_order() {
        let mut r = Reorder::new(0.1);
        r.push(t(2.0), 0, "x");
        r.push(t(3.0), 0, "y");
        // The deadline 2.5 falls between the inputs; the watermark decides what is taken now.
        assert_eq!(r.next_due(Some(t(2.5))), Some(t(2.0 + 0.1)));
        assert_eq!(drain(&mut r, 2.6, Some(2.5)), vec![(2.0, "x"), (2.5 + TICK_AFTER, "tick")]);
        // A deadline that did not move after its tick is not ticked again (no spin).
        assert_eq!(r.next_due(Some(t(2.5))), Some(t(3.1)));
        assert_eq!(drain(&mut r, 10.0, Some(2.5)), vec![(3.0, "y")]);
        // An input stamped at the tick's own time goes first.
        r.push(t(4.0 + TICK_AFTER), 0, "z");
        assert_eq!(drain(&mut r, 10.0, Some(4.0)), vec![(4.0 + TICK_AFTER, "z"), (4.0 + TICK_AFTER, "tick")]);
    }

    #[test]
    fn a_late_input_is_taken_next_with_its_own_stamp_flagged_and_counted() {
        let mut r = Reorder::new(0.1);
        r.push(t(2.0), 0, "x");
        assert_eq!(drain(&mut r, 3.0, None), vec![(2.0, "x")]);
        r.push(t(1.5), 0, "late");
        r.push(t(f64::NAN), 0, "nan");
        r.push(t(2.5), 0, "y");
        assert_eq!(r.late(), 1);
        assert_eq!(r.len(), 2, "a stamp that is not a number is refused");
        // The late one is due at once, even below the watermark, and before a due tick.
        assert_eq!(r.next(t(0.0), Some(t(2.2))), Some(Next::Input { at: t(1.5), input: "late", late: true }));
        assert_eq!(drain(&mut r, 3.0, None), vec![(2.5, "y")]);
    }

    #[test]
    fn flush_takes_everything_left_with_the_ticks_between() {
        let mut r = Reorder::new(10.0);
        r.push(t(3.0), 0, "b");
        r.push(t(1.0), 0, "a");
        assert!(r.next(t(0.0), None).is_none());
        let flushed: Vec<_> = std::iter::from_fn(|| r.next_flush(Some(t(2.0)))).collect();
        assert_eq!(
            flushed,
            vec![
                Next::Input { at: t(1.0), input: "a", late: false },
                Next::Tick { at: t(2.0 + TICK_AFTER) },
                Next::Input { at: t(3.0), input: "b", late: false }
            ]
        );
        assert!(r.next_flush(Some(t(5.0))).is_none(), "no tick after the last input");
    }

    /// The cause of the bag replay that once decided otherwise (issue 13): the battery
    /// learner's two inputs, taken as they arrived, reached it in another order in the replay.
    /// Taken through a [`Reorder`], any arrival order within the window gives the same
    /// decisions and the same learned table.
    #[test]
    fn the_energy_level_decides_alike_whatever_order_its_two_topics_arrive_in() {
        use crate::energy::{self, EnergyConfig, Mode, OnlineConfig, OnlineEnergy};
        use rand::SeedableRng;
        use rand_xoshiro::Xoshiro256PlusPlus;

        #[derive(Clone, Copy, Debug)]
        enum In {
            Volts(f64),
            Mode(Mode),
        }
        // A battery falling through the levels and charging again, the mode flipping around
        // the reading that crosses the threshold (some stamped alike).
        let mut inputs = vec![];
        for k in 0..40 {
            let v = if k < 25 { 5.4 - 0.05 * k as f64 } else { 4.2 + 0.06 * (k - 25) as f64 };
            inputs.push((0.1 * k as f64, 1, In::Volts(v)));
            if k % 7 == 3 {
                let m = if k < 25 { Mode::Playing } else { Mode::Charging };
                inputs.push((0.1 * k as f64 + if k % 2 == 0 { 0.0 } else { 0.001 }, 0, In::Mode(m)));
            }
        }
        let run = |arrival: &[(f64, u8, In)]| {
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
            let table = energy::train(&EnergyConfig::default(), &mut rng).table;
            let online = OnlineConfig { learn_online: true, online_epsilon: 0.2, ..OnlineConfig::default() };
            let mut o = OnlineEnergy::new(table, EnergyConfig::default(), online, 200);
            let mut r = Reorder::new(0.5);
            let mut decisions = vec![];
            for &(s, rank, i) in arrival {
                r.push(t(s), rank, i);
                // The node's loop, woken by each arrival: the watermark is the newest stamp
                // less the window (arrivals are at most 0.1 s out of order here).
                while let Some(Next::Input { input, .. }) = r.next(t(s - 0.5), None) {
                    let step = match input {
                        In::Volts(v) => o.reading(v, &mut rng),
                        In::Mode(m) => o.set_mode(m, &mut rng),
                    };
                    decisions.extend(step.map(|s| (s.decision.action, s.decision.level)));
                }
            }
            while let Some(Next::Input { input, .. }) = r.next_flush(None) {
                let step = match input {
                    In::Volts(v) => o.reading(v, &mut rng),
                    In::Mode(m) => o.set_mode(m, &mut rng),
                };
                decisions.extend(step.map(|s| (s.decision.action, s.decision.level)));
            }
            (decisions, o.table().clone(), r.late())
        };
        let in_order = run(&inputs);
        assert!(in_order.0.len() >= 5, "{:?}", in_order.0);
        // Each mode change arrives after the reading stamped after it (0.1 s later).
        let mut shuffled = inputs.clone();
        let n = shuffled.len();
        for i in (1..n).rev() {
            if matches!(shuffled[i].2, In::Mode(_)) {
                shuffled.swap(i, (i + 1).min(n - 1));
            }
        }
        assert_ne!(format!("{shuffled:?}"), format!("{inputs:?}"));
        let other = run(&shuffled);
        assert_eq!(other.2, 0, "nothing came later than the window");
        assert_eq!(other.0, in_order.0, "another arrival order decided otherwise");
        assert_eq!(other.1, in_order.1, "another arrival order learned another table");
    }
}
