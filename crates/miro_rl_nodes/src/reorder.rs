//! Inputs from several topics, handed on in the order of their stamps.
//!
//! Each topic arrives on a subscriber thread of its own, so two messages published a millisecond
//! apart on two topics can reach a node in either order, and in a different order on every run
//! (and in a `rosbag play` of the run). A node that must decide the same way every time keeps
//! its inputs in a [`Reorder`] and takes an input only once ROS time has passed its stamp by a
//! `window` (the *watermark* is `now - window`): by then every input stamped earlier has arrived,
//! as long as none took longer than `window` on the way. Inputs are taken in the order
//! (stamp, topic rank, arrival): the rank breaks ties between topics the same way every time,
//! and arrival keeps one topic's own order (one connection, one order). An input that comes in
//! stamped before the last one taken is *late*: it is taken next, and counted.
//!
//! Pure logic: no ROS, no clock.

use std::cmp::Ordering;
use std::collections::BTreeMap;

#[derive(Debug, Clone, Copy)]
struct Key {
    t: f64,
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
        self.t.total_cmp(&other.t).then(self.rank.cmp(&other.rank)).then(self.seq.cmp(&other.seq))
    }
}

/// A stamp-ordered buffer of inputs (see the module docs).
#[derive(Debug)]
pub struct Reorder<I> {
    pending: BTreeMap<Key, I>,
    window: f64,
    seq: u64,
    /// Stamp of the last input taken.
    taken: f64,
    late: u64,
}

impl<I> Reorder<I> {
    /// A buffer that holds inputs for `window` seconds (0 or less: takes them as they come).
    pub fn new(window: f64) -> Self {
        Reorder { pending: BTreeMap::new(), window: window.max(0.0), seq: 0, taken: f64::NEG_INFINITY, late: 0 }
    }

    pub fn window(&self) -> f64 {
        self.window
    }

    /// An input stamped `t` (seconds) from the topic of rank `rank`. A non-finite stamp counts
    /// as late (it is taken next).
    pub fn push(&mut self, t: f64, rank: u8, input: I) {
        let t = if t.is_finite() { t } else { f64::NEG_INFINITY };
        if t < self.taken {
            self.late += 1;
        }
        self.seq += 1;
        self.pending.insert(Key { t, rank, seq: self.seq }, input);
    }

    /// The stamp of the next input, taken or not yet.
    pub fn next_stamp(&self) -> Option<f64> {
        self.pending.keys().next().map(|k| k.t)
    }

    /// When the next input is due: its stamp plus the window.
    pub fn next_due(&self) -> Option<f64> {
        self.next_stamp().map(|t| t + self.window)
    }

    /// The next input if its stamp is at or before `watermark`, with its stamp (never before
    /// the last one taken: a late input gets that one's).
    pub fn pop_ready(&mut self, watermark: f64) -> Option<(f64, I)> {
        match self.next_stamp() {
            Some(t) if t <= watermark => self.pop(),
            _ => None,
        }
    }

    /// The next input whatever its stamp (shutting down: everything left is taken, in order).
    pub fn pop(&mut self) -> Option<(f64, I)> {
        let (k, input) = self.pending.pop_first()?;
        self.taken = self.taken.max(k.t);
        Some((self.taken, input))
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

    fn drain(r: &mut Reorder<&'static str>, watermark: f64) -> Vec<(f64, &'static str)> {
        std::iter::from_fn(|| r.pop_ready(watermark)).collect()
    }

    #[test]
    fn takes_inputs_in_stamp_order_once_the_watermark_passes_them() {
        let mut r = Reorder::new(0.2);
        r.push(10.05, 1, "touch");
        r.push(10.0, 0, "person");
        r.push(10.1, 0, "person2");
        assert_eq!(r.next_due(), Some(10.0 + 0.2));
        assert!(drain(&mut r, 9.99).is_empty());
        assert_eq!(drain(&mut r, 10.06), vec![(10.0, "person"), (10.05, "touch")]);
        assert_eq!(drain(&mut r, 11.0), vec![(10.1, "person2")]);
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
            for (t, rank, x) in v {
                r.push(t, rank, x);
            }
            orders.push(drain(&mut r, 100.0));
        }
        assert!(orders.iter().all(|o| o == &orders[0]), "{orders:?}");
        assert_eq!(orders[0].iter().map(|x| x.1).collect::<Vec<_>>(), ["c", "b", "d", "a", "e"]);
    }

    #[test]
    fn a_late_input_is_taken_next_at_the_last_stamp_and_counted() {
        let mut r = Reorder::new(0.1);
        r.push(2.0, 0, "x");
        assert_eq!(drain(&mut r, 3.0), vec![(2.0, "x")]);
        r.push(1.5, 0, "late");
        r.push(f64::NAN, 0, "nan");
        r.push(2.5, 0, "y");
        assert_eq!(r.late(), 2);
        assert_eq!(drain(&mut r, 3.0), vec![(2.0, "nan"), (2.0, "late"), (2.5, "y")]);
    }

    #[test]
    fn pop_takes_everything_left_in_order() {
        let mut r = Reorder::new(10.0);
        r.push(3.0, 0, "b");
        r.push(1.0, 0, "a");
        assert!(r.pop_ready(0.0).is_none());
        assert_eq!(std::iter::from_fn(|| r.pop()).collect::<Vec<_>>(), vec![(1.0, "a"), (3.0, "b")]);
    }
}
