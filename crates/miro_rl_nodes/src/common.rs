//! What every node shares: start-up with errors that keep their cause, private params with
//! errors that name the key (and the config file it came from), the robot name, the data folder,
//! the two clocks (ROS time and a monotonic one, see below), and the two things every callback
//! does: take the node's state ([`Shared`]) and publish ([`Topic`]).
//!
//! Time, in one place:
//! - **ROS time** ([`ros_now`], [`input_time`]) drives everything a node decides or learns: it is
//!   the system clock, or under `/use_sim_time` the `/clock` topic (rosrust 0.9 reads
//!   `/use_sim_time` once at init and then subscribes to `/clock` itself; until the first `/clock`
//!   message ROS time is 0). The learners feed their cores the *header stamp* of each input (the
//!   receive time when the stamp is 0, as from `rostopic pub`), as absolute ROS time in seconds
//!   (f64: about 0.24 µs resolution at today's 1.8e9 s, far below anything the cores time), so a
//!   `rosbag play --clock` of a trial hands them the very same times. Sleeping until a deadline
//!   in ROS time is [`Shared::wait_until`], which works under sim time (slices of at most
//!   [`SIM_SLICE`] re-check the clock) and is still woken at once by a callback or SIGINT.
//! - The **monotonic clock** ([`Clock`], from `Instant`) is for what guards the hardware or the
//!   process rather than the trial: the bridge's sensor staleness, touch debouncing and action
//!   timeout, the mock's physics, the supervisor, and the learners' periodic saves (they bound
//!   what a `kill -9` loses in real seconds, and must go on while sim time stands still).
//!
//! Failure policy, in one place:
//! - A start-up error (bad param, unreadable table, no master) is logged with its whole cause
//!   chain to /rosout and stderr, and the node exits 1 without writing anything.
//! - A panic anywhere in a node is a bug. The state it interrupted may be half-updated, so the
//!   node does not run on (or save) it: the panic is logged and the process exits 101 at once.
//!   The tables on disk are the last ones saved whole (saves are atomic); roslaunch's
//!   `respawn="true"` brings the node back on them. [`Shared::lock`] applies the same rule to a
//!   lock a panicking thread left poisoned, so no callback ever panics in turn.
//! - A failed publish is not fatal: that message is dropped (the next one carries newer state)
//!   and [`Topic::send`] warns, naming the topic, on the 1st, 2nd, 4th, 8th ... failure.
//! - A refused input is counted and warned about, throttled ([`Refusals`]).

use std::error::Error;
use std::fmt::Display;
use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::time::{Duration, Instant};

use miro_rl_core::config::{ConfigError, Validate};
use miro_rl_core::error::Chain;
use miro_rl_core::time::{Clocked, RosTime, WallTime};
use serde::de::DeserializeOwned;

/// Why a node cannot start; [`run`] prints it with its causes.
pub type StartError = Box<dyn Error>;

/// A node's own start-up errors (rosrust's and the store's come through as they are).
#[derive(Debug, thiserror::Error)]
pub enum NodeError {
    #[error("cannot reach the ROS master")]
    Master(#[source] Box<dyn Error>),
    /// A param that is set but cannot be read as the type the node needs.
    #[error("param {name}")]
    Param { name: String, source: Box<dyn Error> },
    /// A param that is read but refused.
    #[error("param {name}: {problem}")]
    BadParam { name: String, problem: String },
    /// A config section (`<rosparam>` loaded) that does not parse or validate; `file` is the
    /// config file it came from, when the launch file says (`~config_file`).
    #[error("{}param {name}", file.as_ref().map(|f| format!("{f}: ")).unwrap_or_default())]
    Config { file: Option<String>, name: String, source: Box<dyn Error> },
    #[error("cannot create data folder {}", path.display())]
    DataDir { path: PathBuf, source: std::io::Error },
    #[error("cannot advertise or subscribe to {topic}")]
    Advertise { topic: String, source: Box<dyn Error> },
}

/// Runs a node: rosrust init (which fails clearly, not with a panic, when no master answers),
/// then `body`. A start-up error is logged to /rosout and stderr with its causes and the process
/// exits 1; a panic exits 101 (see the module docs).
pub fn run(name: &str, body: impl FnOnce() -> Result<(), StartError>) {
    // Started normally, the process becomes the node's supervisor (see `worker`) and never
    // returns; its worker, and a node with MIRO_RL_SUPERVISE=0, go on.
    crate::worker::supervise_unless_worker(name);
    let node = name.to_string();
    let default_hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        if rosrust::is_initialized() {
            rosrust::ros_err!("{node}: internal error, exiting without saving: {info}");
            std::thread::sleep(Duration::from_millis(200)); // let /rosout take it
        }
        default_hook(info);
        std::process::exit(101);
    }));
    let started = crate::worker::try_init(name).map_err(|e| NodeError::Master(Box::new(e)).into());
    if let Err(e) = started.and_then(|_| body()) {
        let text = Chain(e.as_ref()).to_string();
        if rosrust::is_initialized() {
            rosrust::ros_err!("{name}: {text}");
            std::thread::sleep(Duration::from_millis(200));
        }
        eprintln!("{name}: {text}");
        std::process::exit(1);
    }
}

/// A param's full name: `~seed` in node `/miro/battery_learner` is `/miro/battery_learner/seed`.
pub fn resolved(name: &str) -> String {
    match name.strip_prefix('~') {
        Some(rest) => format!("{}/{rest}", rosrust::name()),
        None => name.to_string(),
    }
}

fn is_set(p: &rosrust::api::Parameter) -> bool {
    p.exists().unwrap_or(false)
}

/// A typed private param, or `default` when unset. A param of the wrong type is an error
/// naming the key.
pub fn param<T: DeserializeOwned>(name: &str, default: T) -> Result<T, NodeError> {
    match rosrust::param(name) {
        Some(p) if is_set(&p) => p.get::<T>().map_err(|e| NodeError::Param { name: resolved(name), source: e.into() }),
        _ => Ok(default),
    }
}

/// `~seed`: a whole number from 0 (default 0). A negative seed is refused, not clamped.
pub fn seed() -> Result<u64, NodeError> {
    let seed: i64 = param("~seed", 0)?;
    u64::try_from(seed).map_err(|_| NodeError::BadParam {
        name: resolved("~seed"),
        problem: format!("{seed} is negative; a seed is a whole number from 0"),
    })
}

/// Refuses a param this node no longer reads, saying where its value goes now.
pub fn moved(old: &str, new: &str) -> Result<(), NodeError> {
    match rosrust::param(old) {
        Some(p) if is_set(&p) => Err(NodeError::BadParam {
            name: resolved(old),
            problem: format!("no longer read: set {} instead", resolved(new)),
        }),
        _ => Ok(()),
    }
}

/// Checks params the node read one by one into `value`: a refused field `k` is named as the
/// private param `~k`.
pub fn check_params<T: Validate>(value: &T) -> Result<(), NodeError> {
    value
        .validate("")
        .map_err(|e: ConfigError| NodeError::BadParam { name: resolved(&format!("~{}", e.key)), problem: e.problem })
}

/// A config section loaded by `<rosparam>` under `name` (e.g. `~energy`), validated with key
/// path `key`; the defaults when unset. Errors name the key and, when the launch file passes
/// `~config_file`, the file it came from.
pub fn config_section<T: DeserializeOwned + Validate + Default>(name: &str, key: &str) -> Result<T, NodeError> {
    let file: String = param("~config_file", String::new())?;
    let fail = |source: Box<dyn Error>| NodeError::Config {
        file: Some(file.clone()).filter(|f| !f.is_empty()),
        name: resolved(name),
        source,
    };
    let value: T = match rosrust::param(name) {
        Some(p) if is_set(&p) => p.get::<T>().map_err(|e| fail(ConfigError::new(key, e.to_string()).into()))?,
        _ => T::default(),
    };
    value.validate(key).map_err(|e| fail(e.into()))?;
    Ok(value)
}

/// Keys of a node's private namespace that are about the params rather than params of the node:
/// `config_file` (the YAML file a launch file loaded them from, named in errors).
pub const META_PARAMS: [&str; 1] = ["config_file"];

/// A node's whole private namespace (`~`) as its one parameter struct `T`: one serde struct per
/// node (`#[serde(default, deny_unknown_fields)]`, its `Default` the one place its defaults are
/// written, [`Validate`] for ranges), read in one go. An unknown key, a wrong type or a refused
/// value is an error naming the param (`/miro/battery_learner/energy/learning/discount`) and,
/// when the launch file passes `~config_file`, the file; nothing is clamped or dropped silently.
pub fn node_params<T: DeserializeOwned + Validate + Default>() -> Result<T, NodeError> {
    let file: String = param("~config_file", String::new())?;
    let node = rosrust::name();
    let value: Option<serde_yaml::Value> = match rosrust::param(&node) {
        Some(p) if is_set(&p) => {
            Some(p.get::<serde_yaml::Value>().map_err(|e| NodeError::Param { name: node.clone(), source: e.into() })?)
        }
        _ => None,
    };
    parse_params(value, &node, Some(file).filter(|f| !f.is_empty()))
}

/// [`node_params`] without the master: `value` is the private namespace as read (`None`: nothing
/// set), `node` the node's full name (for the key in errors), `file` the config file, if known.
pub fn parse_params<T: DeserializeOwned + Validate + Default>(
    value: Option<serde_yaml::Value>,
    node: &str,
    file: Option<String>,
) -> Result<T, NodeError> {
    let fail = |e: ConfigError| NodeError::Config {
        file: file.clone(),
        name: if e.key.is_empty() { node.to_string() } else { format!("{node}/{}", e.key.replace('.', "/")) },
        source: e.problem.into(),
    };
    let mut value = match value {
        None => return T::default().validate("").map(|_| T::default()).map_err(fail),
        Some(v) => v,
    };
    if let serde_yaml::Value::Mapping(m) = &mut value {
        for k in META_PARAMS {
            m.remove(k);
        }
    }
    let text = serde_yaml::to_string(&value).map_err(|e| fail(ConfigError::new("", e.to_string())))?;
    miro_rl_core::config::from_yaml::<T>(&text, "").map_err(fail)
}

/// `~robot`, else `$MIRO_ROBOT_NAME`, else `miro`.
pub fn robot_name() -> Result<String, NodeError> {
    let env = std::env::var("MIRO_ROBOT_NAME").ok().filter(|s| !s.is_empty()).unwrap_or_else(|| "miro".into());
    let name: String = param("~robot", env)?;
    if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
        return Err(NodeError::BadParam {
            name: resolved("~robot"),
            problem: format!("{name:?} is not a valid ROS name"),
        });
    }
    Ok(name)
}

/// `~data_dir` (when set and not empty), else `$ROS_HOME/miro_rl/<robot>`, else
/// `~/.ros/miro_rl/<robot>`: one folder per robot, so robots on one master never share tables.
pub fn data_dir() -> Result<PathBuf, NodeError> {
    let robot = robot_name()?;
    let default = std::env::var("ROS_HOME")
        .map(PathBuf::from)
        .or_else(|_| std::env::var("HOME").map(|h| PathBuf::from(h).join(".ros")))
        .unwrap_or_else(|_| PathBuf::from("."))
        .join("miro_rl")
        .join(robot);
    let dir: String = param("~data_dir", String::new())?;
    let dir = if dir.is_empty() { default } else { PathBuf::from(dir) };
    std::fs::create_dir_all(&dir).map_err(|source| NodeError::DataDir { path: dir.clone(), source })?;
    Ok(dir)
}

/// ROS time now, in seconds: the system clock, or `/clock` under `/use_sim_time` (0 until the
/// first `/clock` message). See the module docs.
pub fn ros_now() -> f64 {
    rosrust::now().seconds()
}

/// Whether this node runs on simulated time (`/use_sim_time` true when it started, as rosrust
/// read it at init).
pub fn sim_time() -> bool {
    static SIM: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *SIM.get_or_init(|| rosrust::param("/use_sim_time").and_then(|p| p.get::<bool>().ok()).unwrap_or(false))
}

/// How far ahead of ROS time now a stamp may be before it counts as another host's clock.
pub const MAX_AHEAD: f64 = 1.0;

/// The time of an input, in ROS seconds: its header `stamp`, or ROS time now when the stamp is
/// 0 (`rostopic pub`, a publisher that does not stamp) or more than [`MAX_AHEAD`] ahead of now
/// (another host's clock is ahead: run chrony or NTP). Both fallbacks warn, at most every 10 s.
pub fn input_time(stamp: rosrust::Time, what: &str) -> f64 {
    let now = ros_now();
    if stamp.sec == 0 && stamp.nsec == 0 {
        rosrust::ros_warn_throttle!(10.0, "{what} without a header stamp: using the time it arrived");
        return now;
    }
    let t = stamp.seconds();
    if now > 0.0 && t > now + MAX_AHEAD {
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

/// A time in ROS seconds as a header stamp.
pub fn stamp(t: f64) -> rosrust::Time {
    rosrust::Time::from_nanos((t.max(0.0) * 1e9).round() as i64)
}

/// A header stamped `t` (ROS seconds) in frame `frame_id` (empty: none applies).
pub fn header_at(t: f64, frame_id: &str) -> crate::msgs::std_msgs::Header {
    crate::msgs::std_msgs::Header { stamp: stamp(t), frame_id: frame_id.into(), ..Default::default() }
}

/// A header stamped with ROS time now, in frame `frame_id`.
pub fn header_now(frame_id: &str) -> crate::msgs::std_msgs::Header {
    crate::msgs::std_msgs::Header { stamp: rosrust::now(), frame_id: frame_id.into(), ..Default::default() }
}

// ---- Typed time (miro_rl_core::time): the forms new code uses. The f64 forms above are being
// retired node by node; once no node uses them they go.

/// ROS time now ([`RosTime`]): the system clock, or `/clock` under `/use_sim_time`.
pub fn ros_time() -> RosTime {
    RosTime::from_secs(rosrust::now().seconds())
}

/// The time of an input ([`RosTime`]): its header `stamp`, or ROS time now when the stamp is 0
/// or more than [`MAX_AHEAD`] ahead of now (both warn, throttled). The one stamp guard of the
/// suite: every node takes its inputs' times through it.
pub fn input_stamp(stamp: rosrust::Time, what: &str) -> RosTime {
    RosTime::from_secs(input_time(stamp, what))
}

/// A [`RosTime`] as a header stamp (times before 0 are 0).
pub fn ros_stamp(t: RosTime) -> rosrust::Time {
    stamp(t.secs())
}

/// A header stamped `t` in frame `frame_id` (empty: none applies).
pub fn header(t: RosTime, frame_id: &str) -> crate::msgs::std_msgs::Header {
    header_at(t.secs(), frame_id)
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

/// Something done every `period` seconds (0 or less: never): saves, status reports.
#[derive(Debug)]
pub struct Every {
    period: f64,
    last: f64,
}

impl Every {
    pub fn new(period: f64) -> Self {
        Every { period, last: 0.0 }
    }

    /// True (and the period starts over) when one is due at `now`.
    pub fn due(&mut self, now: f64) -> bool {
        if self.period > 0.0 && now - self.last >= self.period {
            self.last = now;
            true
        } else {
            false
        }
    }

    /// When the next one is due.
    pub fn next(&self) -> Option<f64> {
        (self.period > 0.0).then_some(self.last + self.period)
    }
}

/// Something done every `period` seconds on one clock ([`RosTime`] or [`WallTime`]; 0 or
/// less: never): saves, status reports. The typed form of [`Every`].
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

/// A node's state, shared by its callbacks and its main loop, with a condition variable the
/// main loop sleeps on until it is woken or its next deadline comes.
pub struct Shared<T>(Arc<(Mutex<T>, Condvar)>);

impl<T> Clone for Shared<T> {
    fn clone(&self) -> Self {
        Shared(self.0.clone())
    }
}

impl<T> Shared<T> {
    pub fn new(state: T) -> Self {
        Shared(Arc::new((Mutex::new(state), Condvar::new())))
    }

    /// Takes the state. A lock poisoned by a panicking thread ends the node (see the module docs).
    pub fn lock(&self) -> MutexGuard<'_, T> {
        self.0 .0.lock().unwrap_or_else(|_| poisoned())
    }

    /// Wakes the main loop (a callback changed when it should next act).
    pub fn wake(&self) {
        self.0 .1.notify_all();
    }

    /// Releases the state until [`Self::wake`] or `until` (`None`: until woken).
    pub fn wait<'a>(&'a self, guard: MutexGuard<'a, T>, until: Option<Instant>) -> MutexGuard<'a, T> {
        let cv = &self.0 .1;
        match until {
            None => cv.wait(guard).unwrap_or_else(|_| poisoned()),
            Some(t) => {
                cv.wait_timeout(guard, t.saturating_duration_since(Instant::now())).unwrap_or_else(|_| poisoned()).0
            }
        }
    }

    /// Releases the state until [`Self::wake`], or ROS time `ros` (seconds), or the instant
    /// `wall`, whichever comes first (`None`: no such deadline); under sim time it returns after
    /// at most [`SIM_SLICE`] while a ROS deadline is set, so the caller, which re-checks its
    /// deadlines after every return anyway, follows `/clock` without a busy loop.
    pub fn wait_until<'a>(
        &'a self,
        guard: MutexGuard<'a, T>,
        ros: Option<f64>,
        wall: Option<Instant>,
    ) -> MutexGuard<'a, T> {
        let slice = if sim_time() { SIM_SLICE } else { WALL_SLICE };
        let ros = ros.map(|t| Duration::from_secs_f64((t - ros_now()).clamp(0.0, 3600.0)).min(slice));
        let wall = wall.map(|t| t.saturating_duration_since(Instant::now()));
        let cv = &self.0 .1;
        match ros.into_iter().chain(wall).min() {
            None => cv.wait(guard).unwrap_or_else(|_| poisoned()),
            Some(d) => cv.wait_timeout(guard, d).unwrap_or_else(|_| poisoned()).0,
        }
    }

    /// [`Self::wait_until`] on typed deadlines: ROS time `ros`, wall time `wall` on `clock`.
    pub fn wait_for<'a>(
        &'a self,
        guard: MutexGuard<'a, T>,
        ros: Option<RosTime>,
        wall: Option<WallTime>,
        clock: &Clock,
    ) -> MutexGuard<'a, T> {
        self.wait_until(guard, ros.map(RosTime::secs), wall.map(|t| clock.instant_at(t)))
    }

    /// Wakes the main loop when rosrust shuts down (SIGINT, `rosnode kill`), so a loop that
    /// sleeps until its next deadline still stops at once.
    pub fn wake_on_shutdown(&self)
    where
        T: Send + 'static,
    {
        let me = self.clone();
        std::thread::spawn(move || {
            rosrust::spin();
            me.wake();
        });
    }
}

fn poisoned() -> ! {
    rosrust::ros_err!("a callback panicked while it held the node's state: exiting without saving");
    std::thread::sleep(Duration::from_millis(200));
    std::process::exit(101)
}

/// A publisher that knows its topic and reports failed sends (see the module docs).
pub struct Topic<T: rosrust::Message> {
    publisher: rosrust::Publisher<T>,
    name: String,
    failures: AtomicU64,
}

impl<T: rosrust::Message> Topic<T> {
    pub fn new(name: &str, queue: usize) -> Result<Self, NodeError> {
        let publisher = rosrust::publish(name, queue)
            .map_err(|e| NodeError::Advertise { topic: name.to_string(), source: Box::new(e) })?;
        Ok(Topic { publisher, name: name.to_string(), failures: AtomicU64::new(0) })
    }

    /// The publisher of a declared topic (`crate::iface::topics`), latched when it says so;
    /// `robot` places MiRo-E's own topics under `/<robot>/`.
    pub fn declared(spec: &crate::iface::Spec<T>, robot: &str, queue: usize) -> Result<Self, NodeError> {
        let mut t = Self::new(&spec.resolve(robot), queue)?;
        t.publisher.set_latching(spec.latched);
        Ok(t)
    }

    /// A latched topic: a subscriber that connects later gets the last message at once.
    pub fn latched(name: &str) -> Result<Self, NodeError> {
        let mut t = Self::new(name, 10)?;
        t.publisher.set_latching(true);
        Ok(t)
    }

    /// How many subscribers are connected (publish what is costly to make only when someone listens).
    pub fn subscribers(&self) -> usize {
        self.publisher.subscriber_count()
    }

    pub fn send(&self, msg: T) {
        if let Err(e) = self.publisher.send(msg) {
            let n = self.failures.fetch_add(1, Ordering::Relaxed) + 1;
            if n.is_power_of_two() {
                rosrust::ros_warn!("cannot publish on {}: {} ({n} failed so far)", self.name, Chain(&e));
            }
        }
    }
}

/// Subscribes to a declared topic (`crate::iface::topics`); `robot` places MiRo-E's own topics
/// under `/<robot>/`.
pub fn subscribe<T: rosrust::Message>(
    spec: &crate::iface::Spec<T>,
    robot: &str,
    queue: usize,
    callback: impl Fn(T) + Send + 'static,
) -> Result<rosrust::Subscriber, NodeError> {
    let name = spec.resolve(robot);
    rosrust::subscribe(&name, queue, callback)
        .map_err(|e| NodeError::Advertise { topic: name.clone(), source: Box::new(e) })
}

/// Inputs a node refused: counted (the count goes into its status) and warned about, at most
/// once every 5 s.
#[derive(Debug, Default)]
pub struct Refusals {
    count: u64,
}

impl Refusals {
    pub fn refuse(&mut self, what: impl Display) {
        self.count += 1;
        rosrust::ros_warn_throttle!(5.0, "ignoring {what} ({} refused so far)", self.count);
    }

    pub fn count(&self) -> u64 {
        self.count
    }
}

/// `std_srvs/Trigger` response; an error is reported with its causes.
pub fn trigger<E: Error + 'static>(result: Result<String, E>) -> crate::msgs::std_srvs::TriggerRes {
    match result {
        Ok(message) => crate::msgs::std_srvs::TriggerRes { success: true, message },
        Err(e) => crate::msgs::std_srvs::TriggerRes { success: false, message: Chain(&e).to_string() },
    }
}

/// `std_srvs/SetBool` response.
pub fn set_bool(message: String) -> crate::msgs::std_srvs::SetBoolRes {
    crate::msgs::std_srvs::SetBoolRes { success: true, message }
}
