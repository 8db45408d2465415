//! How old each input a node depends on is, and when one goes stale or comes back. Sans-IO:
//! the node says when a valid message arrived ([`Freshness::seen`]) and asks what changed
//! ([`Freshness::update`]) with its own clock's time; this never reads a clock. It works on
//! either clock ([`Clocked`]): the learners watch their inputs on ROS time ([`RosTime`], the
//! default), the bridge its sensor streams on wall time ([`crate::time::WallTime`]).
//!
//! An input with a threshold (`stale_after`) is stale once no valid message has come for that
//! long, counting from the start when none has come yet; each change is reported once
//! ([`Change::WentStale`], [`Change::Recovered`]). An input without one only has an age (a
//! latched topic sent on change, or one that is silent by design, such as sound onsets).
//! Refused messages are never handed to `seen`, so garbage does not count as fresh.

use crate::config::{check_range, ConfigError, Validate};
use crate::time::{Clocked, RosTime};
use crate::vocab::Vocab;

/// The largest threshold accepted, seconds (an hour).
pub const MAX_STALE_AFTER: f64 = 3600.0;

/// Each watched input and its threshold in seconds (`None`: age only). Validated as the node's
/// params `~<input>_stale_after`: finite, in (0, [`MAX_STALE_AFTER`]].
#[derive(Debug, Clone, PartialEq)]
pub struct Thresholds<K>(pub Vec<(K, Option<f64>)>);

impl<K: Vocab> Validate for Thresholds<K> {
    fn validate(&self, prefix: &str) -> Result<(), ConfigError> {
        for (i, (k, t)) in self.0.iter().enumerate() {
            if self.0[..i].iter().any(|(other, _)| other == k) {
                return Err(ConfigError::new(crate::config::join(prefix, k.text()), "watched twice"));
            }
            if let Some(t) = t {
                check_range(prefix, &format!("{}_stale_after", k.text()), *t, 0.0, MAX_STALE_AFTER, true)?;
            }
        }
        Ok(())
    }
}

/// A change of an input's freshness, reported once.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Change<K> {
    /// No valid message for the input's threshold: `age` seconds since the last one, `None`
    /// when none has come since the start.
    WentStale { input: K, age: Option<f64> },
    /// A valid message again, after `gap` seconds without one (since the last, or the start).
    Recovered { input: K, gap: f64 },
}

#[derive(Debug, Clone, PartialEq)]
struct Watch<K, C> {
    input: K,
    stale_after: Option<f64>,
    last: Option<C>,
    stale: bool,
}

/// The ages of a node's inputs, on clock `C`. See the module docs.
#[derive(Debug, Clone, PartialEq)]
pub struct Freshness<K, C: Clocked = RosTime> {
    start: C,
    inputs: Vec<Watch<K, C>>,
}

impl<K: Vocab, C: Clocked> Freshness<K, C> {
    /// Watches `thresholds` from time `start` (nothing seen yet). The thresholds must have passed
    /// [`Validate`]; an invalid one is refused here too.
    pub fn new(start: C, thresholds: &Thresholds<K>) -> Result<Self, ConfigError> {
        thresholds.validate("")?;
        let inputs =
            thresholds.0.iter().map(|&(input, stale_after)| Watch { input, stale_after, last: None, stale: false });
        Ok(Freshness { start, inputs: inputs.collect() })
    }

    fn get(&self, input: K) -> Option<&Watch<K, C>> {
        self.inputs.iter().find(|w| w.input == input)
    }

    /// A valid message of `input` arrived at `now`. A stale input recovers (reported in `out`).
    /// An input that is not watched, or a time that is not finite, changes nothing; a time
    /// before the last one seen (a clock that stepped back) is taken as it is.
    pub fn seen(&mut self, input: K, now: C, out: &mut Vec<Change<K>>) {
        if !now.is_finite() {
            return;
        }
        let start = self.start;
        let Some(w) = self.inputs.iter_mut().find(|w| w.input == input) else { return };
        if w.stale {
            w.stale = false;
            out.push(Change::Recovered { input, gap: (now - w.last.unwrap_or(start)).max(0.0) });
        }
        w.last = Some(now);
    }

    /// Inputs that went stale by `now` are reported in `out` (each once).
    pub fn update(&mut self, now: C, out: &mut Vec<Change<K>>) {
        if !now.is_finite() {
            return;
        }
        let start = self.start;
        for w in &mut self.inputs {
            let Some(after) = w.stale_after else { continue };
            let silent = now - w.last.unwrap_or(start);
            if !w.stale && silent >= after {
                w.stale = true;
                out.push(Change::WentStale { input: w.input, age: w.last.map(|_| silent) });
            }
        }
    }

    /// Seconds since the last valid message of `input` at `now` (never negative); `None`: none
    /// yet, or not watched.
    pub fn age(&self, input: K, now: C) -> Option<f64> {
        self.get(input)?.last.map(|t| (now - t).max(0.0))
    }

    /// The age as a status message carries it: +inf when nothing has come yet (or not watched).
    pub fn age_or_inf(&self, input: K, now: C) -> f64 {
        self.age(input, now).unwrap_or(f64::INFINITY)
    }

    /// Stale as of the last [`Self::update`] or [`Self::seen`].
    pub fn is_stale(&self, input: K) -> bool {
        self.get(input).is_some_and(|w| w.stale)
    }

    /// The stale inputs, in the order they are watched.
    pub fn stale(&self) -> impl Iterator<Item = K> + '_ {
        self.inputs.iter().filter(|w| w.stale).map(|w| w.input)
    }

    /// Labels of the stale inputs (a status message's `stale` list).
    pub fn stale_labels(&self) -> Vec<String> {
        self.stale().map(|k| k.text().to_string()).collect()
    }

    /// The next time an input that is fresh now goes stale, if no message comes before.
    pub fn deadline(&self) -> Option<C> {
        self.inputs
            .iter()
            .filter(|w| !w.stale)
            .filter_map(|w| Some(w.last.unwrap_or(self.start) + w.stale_after?))
            .min_by(C::total_cmp)
    }

    /// Watches from `start` again, as if nothing had been seen yet and nothing were stale (a
    /// node on simulated time whose clock started only after the node did).
    pub fn restart(&mut self, start: C) {
        self.start = start;
        for w in &mut self.inputs {
            w.last = None;
            w.stale = false;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::time::WallTime;
    use crate::vocab::Feed;

    fn r(t: f64) -> RosTime {
        RosTime::from_secs(t)
    }

    fn watch() -> Freshness<Feed> {
        let t =
            Thresholds(vec![(Feed::Battery, Some(5.0)), (Feed::MotionState, Some(2.0)), (Feed::EnergyDecision, None)]);
        Freshness::new(r(10.0), &t).unwrap()
    }

    #[test]
    fn nothing_seen_goes_stale_after_its_threshold_from_the_start() {
        let mut f = watch();
        let mut out = vec![];
        f.update(r(11.9), &mut out);
        assert!(out.is_empty() && f.stale().next().is_none());
        assert_eq!(f.deadline(), Some(r(12.0)));
        f.update(r(12.0), &mut out);
        assert_eq!(out, [Change::WentStale { input: Feed::MotionState, age: None }]);
        f.update(r(15.0), &mut out);
        assert_eq!(out[1], Change::WentStale { input: Feed::Battery, age: None });
        assert_eq!(f.stale_labels(), ["battery", "motion_state"]);
        assert_eq!(f.age(Feed::Battery, r(15.0)), None);
        assert_eq!(f.age_or_inf(Feed::Battery, r(15.0)), f64::INFINITY);
        // A feed without a threshold is never stale, whatever its age.
        f.update(r(1e6), &mut out);
        assert_eq!(out.len(), 2);
        assert!(!f.is_stale(Feed::EnergyDecision));
        assert_eq!(f.deadline(), None);
    }

    #[test]
    fn stale_and_recovered_are_reported_once_each() {
        let mut f = watch();
        let mut out = vec![];
        f.seen(Feed::Battery, r(11.0), &mut out);
        f.seen(Feed::Battery, r(12.0), &mut out);
        f.update(r(16.9), &mut out);
        assert!(out.iter().all(|c| !matches!(c, Change::WentStale { input: Feed::Battery, .. })));
        assert!((f.age(Feed::Battery, r(16.5)).unwrap() - 4.5).abs() < 1e-12);
        out.clear();
        f.update(r(17.0), &mut out);
        assert_eq!(out, [Change::WentStale { input: Feed::Battery, age: Some(5.0) }]);
        f.update(r(18.0), &mut out);
        f.update(r(19.0), &mut out);
        assert_eq!(out.len(), 1, "{out:?}");
        assert!(f.is_stale(Feed::Battery));
        f.seen(Feed::Battery, r(20.0), &mut out);
        assert_eq!(out[1], Change::Recovered { input: Feed::Battery, gap: 8.0 });
        assert!(!f.is_stale(Feed::Battery));
        f.seen(Feed::Battery, r(20.1), &mut out);
        assert_eq!(out.len(), 2);
        // motion_state went stale at 12 and stays so: only the battery is due.
        assert!(f.is_stale(Feed::MotionState));
        assert_eq!(f.deadline(), Some(r(20.1 + 5.0)));
    }

    #[test]
    fn recovering_from_never_seen_counts_the_gap_from_the_start() {
        let mut f = watch();
        let mut out = vec![];
        f.update(r(13.0), &mut out);
        f.seen(Feed::MotionState, r(14.5), &mut out);
        assert_eq!(
            out,
            [
                Change::WentStale { input: Feed::MotionState, age: None },
                Change::Recovered { input: Feed::MotionState, gap: 4.5 }
            ]
        );
    }

    #[test]
    fn odd_times_and_unwatched_inputs_change_nothing() {
        let mut f = watch();
        let before = f.clone();
        let mut out = vec![];
        f.seen(Feed::Person, r(11.0), &mut out);
        f.seen(Feed::Battery, r(f64::NAN), &mut out);
        f.update(r(f64::NAN), &mut out);
        f.update(r(f64::INFINITY), &mut out);
        assert_eq!(f, before);
        assert!(out.is_empty());
        assert_eq!(f.age(Feed::Person, r(12.0)), None);
        // A clock that steps back gives an age of 0, never a negative one.
        f.seen(Feed::Battery, r(20.0), &mut out);
        assert_eq!(f.age(Feed::Battery, r(19.0)), Some(0.0));
    }

    #[test]
    fn thresholds_are_validated_with_the_param_name() {
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY, MAX_STALE_AFTER * 2.0] {
            let t = Thresholds(vec![(Feed::Battery, Some(bad))]);
            let e = t.validate("").unwrap_err();
            assert_eq!(e.key, "battery_stale_after", "{bad}");
            assert!(Freshness::new(r(0.0), &t).is_err());
        }
        let twice = Thresholds(vec![(Feed::Battery, Some(1.0)), (Feed::Battery, None)]);
        assert!(twice.validate("").is_err());
        assert!(Thresholds(vec![(Feed::Battery, Some(MAX_STALE_AFTER))]).validate("").is_ok());
    }

    #[test]
    fn works_on_wall_time_too() {
        let t = Thresholds(vec![(Feed::Ball, Some(0.5))]);
        let mut f = Freshness::new(WallTime::from_secs(0.0), &t).unwrap();
        let mut out = vec![];
        f.seen(Feed::Ball, WallTime::from_secs(1.0), &mut out);
        assert_eq!(f.deadline(), Some(WallTime::from_secs(1.5)));
        f.update(WallTime::from_secs(1.5), &mut out);
        assert_eq!(out, [Change::WentStale { input: Feed::Ball, age: Some(0.5) }]);
        f.restart(WallTime::from_secs(2.0));
        assert!(!f.is_stale(Feed::Ball) && f.age(Feed::Ball, WallTime::from_secs(3.0)).is_none());
        assert_eq!(f.deadline(), Some(WallTime::from_secs(2.5)));
    }
}
