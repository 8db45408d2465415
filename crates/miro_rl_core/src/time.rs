//! The suite's two clocks, as two types that cannot be mixed by accident.
//!
//! - [`RosTime`]: robot time, in seconds of ROS time (header stamps; the system clock, or
//!   `/clock` under `/use_sim_time`). Everything a learner decides or learns runs on it, so a
//!   `rosbag play --clock` of a trial replays it.
//! - [`WallTime`]: seconds on a monotonic clock (a node's `Instant` since it started). What
//!   guards the hardware or the process runs on it: sensor staleness, debounce, action
//!   timeouts, the master watch, periodic saves. It goes on while a simulated clock stands still.
//!
//! Both are points in time; the difference of two points of one clock is a plain `f64` of
//! seconds, and a point plus seconds is a point of the same clock. There is no conversion from
//! one clock to the other and no `From<f64>`: a number becomes a time only by
//! [`RosTime::from_secs`] or [`WallTime::from_secs`], where the reader sees which clock it is.
//! Cores that run on one clock say so by the type they take; a core used on either clock (such
//! as [`crate::freshness::Freshness`]) is generic over [`Clocked`].

use std::cmp::Ordering;
use std::fmt;
use std::ops::{Add, AddAssign, Sub, SubAssign};

/// What both clocks' time points can do: generic code (ages, deadlines) works on either.
pub trait Clocked:
    Copy + PartialEq + PartialOrd + fmt::Debug + Add<f64, Output = Self> + Sub<f64, Output = Self> + Sub<Self, Output = f64>
{
    /// This clock's name, for messages.
    const CLOCK: &'static str;
    fn from_secs(secs: f64) -> Self;
    fn secs(self) -> f64;
    /// Whether the time is a finite number (a NaN or infinite time is refused by the cores).
    fn is_finite(self) -> bool {
        self.secs().is_finite()
    }
    /// A total order, NaN last (for `min_by`/`max_by`).
    fn total_cmp(&self, other: &Self) -> Ordering {
        self.secs().total_cmp(&other.secs())
    }
    /// The earlier of two times.
    fn earliest(self, other: Self) -> Self {
        if other.total_cmp(&self) == Ordering::Less {
            other
        } else {
            self
        }
    }
}

macro_rules! clock_type {
    ($(#[$doc:meta])* $name:ident, $label:literal) => {
        $(#[$doc])*
        #[derive(Clone, Copy, Debug, Default, PartialEq, PartialOrd)]
        pub struct $name(f64);

        impl $name {
            /// The time `secs` seconds on this clock.
            pub const fn from_secs(secs: f64) -> Self {
                $name(secs)
            }
            /// Seconds on this clock.
            pub const fn secs(self) -> f64 {
                self.0
            }
        }

        impl Clocked for $name {
            const CLOCK: &'static str = $label;
            fn from_secs(secs: f64) -> Self {
                $name(secs)
            }
            fn secs(self) -> f64 {
                self.0
            }
        }

        impl Add<f64> for $name {
            type Output = $name;
            fn add(self, secs: f64) -> $name {
                $name(self.0 + secs)
            }
        }

        impl AddAssign<f64> for $name {
            fn add_assign(&mut self, secs: f64) {
                self.0 += secs;
            }
        }

        impl Sub<f64> for $name {
            type Output = $name;
            fn sub(self, secs: f64) -> $name {
                $name(self.0 - secs)
            }
        }

        impl SubAssign<f64> for $name {
            fn sub_assign(&mut self, secs: f64) {
                self.0 -= secs;
            }
        }

        /// The seconds from `rhs` to `self`.
        impl Sub<$name> for $name {
            type Output = f64;
            fn sub(self, rhs: $name) -> f64 {
                self.0 - rhs.0
            }
        }

        impl fmt::Display for $name {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                match f.precision() {
                    Some(p) => write!(f, "{:.*} s ({})", p, self.0, $label),
                    None => write!(f, "{} s ({})", self.0, $label),
                }
            }
        }
    };
}

clock_type!(
    /// A point in robot (ROS) time, in seconds. See the module docs.
    RosTime,
    "ROS time"
);
clock_type!(
    /// A point on a monotonic (wall) clock, in seconds since the node's start. See the module docs.
    WallTime,
    "wall clock"
);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn points_and_durations() {
        let t = RosTime::from_secs(10.0);
        assert_eq!((t + 2.5).secs(), 12.5);
        assert_eq!((t + 2.5) - t, 2.5);
        assert_eq!((t - 1.0).secs(), 9.0);
        let mut w = WallTime::from_secs(1.0);
        w += 0.5;
        assert_eq!(w.secs(), 1.5);
        assert!(RosTime::from_secs(1.0) < RosTime::from_secs(2.0));
        assert_eq!(format!("{:.1}", RosTime::from_secs(3.25)), "3.2 s (ROS time)");
    }

    #[test]
    fn generic_code_works_on_either_clock() {
        fn age<T: Clocked>(now: T, seen: T) -> f64 {
            now - seen
        }
        assert_eq!(age(RosTime::from_secs(5.0), RosTime::from_secs(2.0)), 3.0);
        assert_eq!(age(WallTime::from_secs(5.0), WallTime::from_secs(4.0)), 1.0);
        assert_eq!(RosTime::from_secs(f64::NAN).earliest(RosTime::from_secs(1.0)).secs(), 1.0);
        assert!(!WallTime::from_secs(f64::INFINITY).is_finite());
    }
}
