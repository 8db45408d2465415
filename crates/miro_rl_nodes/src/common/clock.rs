//! The two clocks (see the module docs of `common`): ROS time and its stamp guard, header
//! helpers, and the monotonic `Clock`, `WallRate` and `Periodic`.

use std::time::{Duration, Instant};

use miro_rl_core::time::{Clocked, RosTime, WallTime};

/// Whether this node runs on simulated time (`/use_sim_time` true when it started, as rosrust
/// read it at init).
pub fn sim_time() -> bool {
    static SIM: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *SIM.get_or_init(|| rosrust::param("/use_sim_time").and_then(|p| p.get::<bool>().ok()).unwrap_or(false))
}

/// How far ahead of ROS time now a stamp may be before it counts as another host's clock (s).
pub const MAX_AHEAD: f64 = 1.0;

/// ROS time now ([`RosTime`]): the system clock, or `/clock` under `/use_sim_time` (0 until the
/// first `/clock` message). See the module docs.
pub fn ros_time() -> RosTime {
    RosTime::from_secs(rosrust::now().seconds())
}

/// The time of an input ([`RosTime`]): its header `stamp`, or ROS time now when the stamp is 0
/// (`rostopic pub`, a publisher that does not stamp) or more than [`MAX_AHEAD`] ahead of now
/// (another host's clock is ahead: run chrony or NTP). Both fallbacks warn, at most every 10 s.
/// The one stamp guard of the suite: every node takes its inputs' times through it.
pub fn input_stamp(stamp: rosrust::Time, what: &str) -> RosTime {
    let now = ros_time();
    if stamp.sec == 0 && stamp.nsec == 0 {
        rosrust::ros_warn_throttle!(10.0, "{what} without a header stamp: using the time it arrived");
        return now;
    }
    let t = RosTime::from_secs(stamp.seconds());
    if now.secs() > 0.0 && t - now > MAX_AHEAD {
        rosrust::ros_warn_throttle!(
            10.0,
            "{what} stamped {:.3} s ahead of this host's ROS time (are the hosts' clocks synchronised?): \
             using the time it arrived",
            t - now
        );
        return now;
    }
    t
}

/// A [`RosTime`] as a header stamp (times before 0 are 0).
pub fn ros_stamp(t: RosTime) -> rosrust::Time {
    rosrust::Time::from_nanos((t.secs().max(0.0) * 1e9).round() as i64)
}

/// A header stamped `t` in frame `frame_id` (empty: none applies).
pub fn header(t: RosTime, frame_id: &str) -> crate::msgs::std_msgs::Header {
    crate::msgs::std_msgs::Header { stamp: ros_stamp(t), frame_id: frame_id.into(), ..Default::default() }
}

/// The longest a [`Shared::wait_until`] sleeps on a deadline in ROS time before it looks at the
/// clock again, under sim time (`/clock` may run at any rate, or stand still).
pub const SIM_SLICE: Duration = Duration::from_millis(20);
/// The same on wall-clock ROS time (catches the system clock being set).
pub const WALL_SLICE: Duration = Duration::from_secs(1);

/// Seconds since the node started, on the monotonic clock: for hardware timeouts and saves, not
/// for decisions (see the module docs).
#[derive(Debug, Clone, Copy)]
pub struct Clock(Instant);

impl Clock {
    pub fn start() -> Self {
        Clock(Instant::now())
    }

    pub fn now(&self) -> f64 {
        self.0.elapsed().as_secs_f64()
    }

    /// The instant at clock time `t`.
    pub fn instant(&self, t: f64) -> Instant {
        self.0 + Duration::from_secs_f64(t.max(0.0))
    }

    /// Now, as a [`WallTime`].
    pub fn wall(&self) -> WallTime {
        WallTime::from_secs(self.now())
    }

    /// The instant at wall time `t`.
    pub fn instant_at(&self, t: WallTime) -> Instant {
        self.instant(t.secs())
    }
}

/// A fixed rate on the monotonic clock, for loops paced by hardware (the bridge's control frames,
/// the mock robot's sensors). rosrust's `rate()` sleeps on ROS time, which under `/use_sim_time`
/// stands still (and ignores SIGINT) until someone publishes `/clock`.
#[derive(Debug)]
pub struct WallRate {
    period: Duration,
    next: Instant,
}

impl WallRate {
    /// `hz` ticks per second (clamped to 0.01..10000).
    pub fn new(hz: f64) -> Self {
        let hz = if hz.is_finite() { hz.clamp(0.01, 10_000.0) } else { 1.0 };
        WallRate { period: Duration::from_secs_f64(1.0 / hz), next: Instant::now() }
    }

    /// Sleeps until the next tick; a late tick does not try to catch up.
    pub fn sleep(&mut self) {
        self.next += self.period;
        let now = Instant::now();
        if self.next > now {
            std::thread::sleep(self.next - now);
        } else {
            self.next = now;
        }
    }
}

/// Something done every `period` seconds on one clock ([`RosTime`] or [`WallTime`]; 0 or
/// less: never): saves, status reports.
#[derive(Debug)]
pub struct Periodic<C: Clocked> {
    period: f64,
    last: Option<C>,
    start: C,
}

impl<C: Clocked> Periodic<C> {
    /// The first one is due `period` after `start`.
    pub fn new(period: f64, start: C) -> Self {
        Periodic { period, last: None, start }
    }

    /// True (and the period starts over) when one is due at `now`.
    pub fn due(&mut self, now: C) -> bool {
        let last = self.last.unwrap_or(self.start);
        if self.period > 0.0 && now - last >= self.period {
            self.last = Some(now);
            true
        } else {
            false
        }
    }

    /// When the next one is due.
    pub fn next(&self) -> Option<C> {
        (self.period > 0.0).then(|| self.last.unwrap_or(self.start) + self.period)
    }
}
