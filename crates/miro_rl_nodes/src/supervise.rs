//! Surviving a restart of the ROS master. rosrust registers a node once, at init, and can be
//! initialised once per process: after a new master appears nothing of the node is registered
//! and its parameters are gone. So each node binary, started normally, becomes a small
//! supervisor, not a ROS node itself, that
//!
//! 1. waits for the master, then starts the real node (the *worker*: the same executable and
//!    arguments, with [`WORKER_ENV`] set) in a process group of its own;
//! 2. polls the master over plain XML-RPC ([`xmlrpc`]) every `period`: its pid, whether the
//!    worker's name is registered (by the worker: its slave API's pid must be the worker's),
//!    and the node's private parameters (`/<ns>/<node>/...`) plus a few globals, which it keeps
//!    as a snapshot;
//! 3. when a *new* master appears (another pid; or the same master no longer knows the node),
//!    restores the snapshot on it (only what is missing), stops the worker with SIGINT (learners
//!    save their tables; SIGTERM then SIGKILL if it hangs) and starts it again: it registers,
//!    reads the same parameters and loads the saved tables;
//! 4. while no master answers, leaves the worker alone (it keeps its state, saves on schedule);
//! 5. forwards SIGINT/SIGTERM/SIGHUP to the worker and exits with the worker's status; when the
//!    worker dies by itself (a crash, kill -9) it exits with that status too, so roslaunch's
//!    `respawn` and `required` see what they would see without a supervisor.
//!
//! The decisions are made by [`Watch`], sans-IO: observations in, [`Event`]s out.
//! `MIRO_RL_SUPERVISE=0` turns the supervisor off (the node runs in-process, as before).

pub mod xmlrpc;

use std::collections::BTreeMap;
use std::process::{Child, Command, ExitStatus};
use std::sync::atomic::{AtomicI32, AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use xmlrpc::{Error as RpcError, Value};

/// Set in the worker's environment (to the supervisor's pid).
pub const WORKER_ENV: &str = "MIRO_RL_WORKER";
/// `0` (or `false`, `off`, `no`): no supervisor.
pub const SUPERVISE_ENV: &str = "MIRO_RL_SUPERVISE";
/// Seconds between two polls of the master (default 0.5).
pub const PERIOD_ENV: &str = "MIRO_RL_SUPERVISE_PERIOD";
/// Set in a restarted worker's environment: how many times it was restarted, and why.
pub const RESTARTS_ENV: &str = "MIRO_RL_WORKER_RESTARTS";
pub const REASON_ENV: &str = "MIRO_RL_WORKER_REASON";

/// Global parameters the nodes read, restored with the private ones.
pub const GLOBALS: &[&str] = &["/use_sim_time"];

/// Whether this process runs as the worker of a supervisor.
pub fn is_worker() -> bool {
    std::env::var_os(WORKER_ENV).is_some()
}

/// Whether a node started now should become a supervisor.
pub fn enabled() -> bool {
    if is_worker() {
        return false;
    }
    !matches!(
        std::env::var(SUPERVISE_ENV).unwrap_or_default().to_ascii_lowercase().as_str(),
        "0" | "false" | "off" | "no"
    )
}

/// The first thing a node's `main` does (in [`crate::common::run`]): unless this process is a
/// worker or supervision is off, it becomes the supervisor and never returns.
pub fn supervise_unless_worker(default_name: &str) {
    if enabled() {
        std::process::exit(supervise(default_name));
    }
}

/// rosrust init. A worker retries for up to 30 s (its master may be restarting under it: the
/// supervisor started it because a master answered), and says in /rosout when it is a restart.
pub fn try_init(name: &str) -> Result<(), rosrust::error::Error> {
    let start = Instant::now();
    loop {
        match rosrust::try_init(name) {
            Ok(()) => break,
            Err(e) if !is_worker() || start.elapsed() > Duration::from_secs(30) => return Err(e),
            Err(_) => std::thread::sleep(Duration::from_millis(100)),
        }
    }
    let restarts: u32 = std::env::var(RESTARTS_ENV).ok().and_then(|s| s.parse().ok()).unwrap_or(0);
    if restarts > 0 {
        let reason = std::env::var(REASON_ENV).unwrap_or_default();
        rosrust::ros_warn!("restarted by its supervisor ({reason}; restart {restarts}): registered again");
    }
    Ok(())
}

/// Who holds the node's name on the master.
#[derive(Debug, Clone, PartialEq)]
pub enum Registration {
    Absent,
    /// Our worker, at this slave URI.
    Ours(String),
    /// Another process (a second copy of the node?) at this URI.
    Other(String),
}

/// Parameters as read from a master: `None` where a key is not set.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Params {
    pub private: Option<Value>,
    pub globals: BTreeMap<String, Option<Value>>,
}

/// One poll of the master. The IO layer reads the params *before* the pid, so params that came
/// with the known pid came from the known master (a master restart between the two reads shows
/// as a new pid, and those params are not taken into the snapshot).
#[derive(Debug, Clone, PartialEq)]
pub enum Observation {
    Unreachable,
    Master { pid: i32, node: Registration, params: Option<Params> },
}

/// What [`Watch`] reports and asks for.
#[derive(Debug, Clone, PartialEq)]
pub enum Event {
    /// The first master answered: start the worker, then call [`Watch::spawned`].
    Spawn {
        master_pid: i32,
    },
    Registered {
        uri: String,
    },
    MasterLost,
    MasterBack {
        pid: i32,
        same: bool,
    },
    /// Another process holds the node's name: nothing is restarted (the two would fight).
    NameTaken {
        uri: String,
    },
    SnapshotChanged,
    /// A restart is due but waits until `at` (restarts whose worker never registered back off).
    Backoff {
        at: f64,
        reason: String,
    },
    /// Restore [`Watch::restore_plan`] on the master, restart the worker, call [`Watch::spawned`].
    Restart {
        reason: String,
    },
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Phase {
    WaitingForMaster,
    /// The worker runs but has not registered with this master yet.
    Starting,
    Running,
    /// A restart was asked for; waiting for [`Watch::spawned`].
    Restarting,
}

/// The master-change state machine (sans-IO).
#[derive(Debug)]
pub struct Watch {
    phase: Phase,
    down: bool,
    master_pid: Option<i32>,
    worker_uri: Option<String>,
    snapshot: Params,
    /// Restarts in a row whose worker never registered.
    failures: u32,
    not_before: f64,
    pending: Option<String>,
    name_taken: bool,
    pub min_backoff: f64,
    pub max_backoff: f64,
}

impl Default for Watch {
    fn default() -> Self {
        Self::new()
    }
}

impl Watch {
    pub fn new() -> Self {
        Watch {
            phase: Phase::WaitingForMaster,
            down: false,
            master_pid: None,
            worker_uri: None,
            snapshot: Params::default(),
            failures: 0,
            not_before: f64::NEG_INFINITY,
            pending: None,
            name_taken: false,
            min_backoff: 1.0,
            max_backoff: 30.0,
        }
    }

    /// The worker's slave URI once it registered with the current master.
    pub fn worker_uri(&self) -> Option<&str> {
        self.worker_uri.as_deref()
    }

    pub fn snapshot(&self) -> &Params {
        &self.snapshot
    }

    pub fn is_running(&self) -> bool {
        self.phase == Phase::Running && !self.down
    }

    /// The worker was (re)started.
    pub fn spawned(&mut self) {
        self.phase = Phase::Starting;
        self.worker_uri = None;
        self.name_taken = false;
    }

    /// Delay before the next restart: 0 after a restart that worked, then min, 2 min, ... max.
    fn backoff(&self) -> f64 {
        if self.failures == 0 {
            0.0
        } else {
            (self.min_backoff * 2f64.powi(self.failures as i32 - 1)).min(self.max_backoff)
        }
    }

    fn restart(&mut self, reason: String, now: f64, events: &mut Vec<Event>) {
        if now < self.not_before {
            if self.pending.is_none() {
                events.push(Event::Backoff { at: self.not_before, reason: reason.clone() });
            }
            self.pending = Some(reason);
            return;
        }
        self.pending = None;
        self.failures += 1;
        self.not_before = now + self.backoff();
        self.phase = Phase::Restarting;
        self.worker_uri = None;
        events.push(Event::Restart { reason });
    }

    pub fn handle(&mut self, obs: Observation, now: f64, events: &mut Vec<Event>) {
        let (pid, node, params) = match obs {
            Observation::Unreachable => {
                if !self.down && self.phase != Phase::WaitingForMaster {
                    events.push(Event::MasterLost);
                }
                self.down = true;
                return;
            }
            Observation::Master { pid, node, params } => (pid, node, params),
        };
        if self.phase == Phase::Restarting {
            return;
        }
        let Some(known) = self.master_pid else {
            self.master_pid = Some(pid);
            self.down = false;
            self.take(params);
            events.push(Event::Spawn { master_pid: pid });
            return;
        };
        if self.down {
            self.down = false;
            events.push(Event::MasterBack { pid, same: pid == known });
        }
        if pid != known {
            self.master_pid = Some(pid);
            self.restart(format!("a new master (pid {pid}, was {known})"), now, events);
            return;
        }
        self.take_and_report(params, events);
        match node {
            Registration::Ours(uri) => {
                // It registered with this master after all: a restart still waiting is not needed.
                self.pending = None;
                if self.worker_uri.as_deref() != Some(uri.as_str()) {
                    self.worker_uri = Some(uri.clone());
                    self.phase = Phase::Running;
                    self.failures = 0;
                    self.not_before = f64::NEG_INFINITY;
                    self.name_taken = false;
                    events.push(Event::Registered { uri });
                }
            }
            Registration::Other(uri) => {
                if !self.name_taken {
                    self.name_taken = true;
                    events.push(Event::NameTaken { uri });
                }
            }
            Registration::Absent => {
                if let Some(reason) = self.pending.clone() {
                    self.restart(reason, now, events);
                } else if self.phase == Phase::Running {
                    self.restart("the master no longer knows the node".into(), now, events);
                }
            }
        }
    }

    fn take(&mut self, params: Option<Params>) -> bool {
        match params {
            Some(p) if p != self.snapshot => {
                self.snapshot = p;
                true
            }
            _ => false,
        }
    }

    fn take_and_report(&mut self, params: Option<Params>, events: &mut Vec<Event>) {
        if self.take(params) {
            events.push(Event::SnapshotChanged);
        }
    }

    /// What to set on a master whose params are `current` so that the snapshot is there again:
    /// `(key, value)` pairs, only for what is missing (nothing set on the new master is
    /// overwritten). `private_ns` is the node's full name.
    pub fn restore_plan(&self, private_ns: &str, current: &Params) -> Vec<(String, Value)> {
        let mut out = vec![];
        if let Some(snap) = &self.snapshot.private {
            missing(private_ns, snap, current.private.as_ref(), &mut out);
        }
        for (key, v) in &self.snapshot.globals {
            if let Some(v) = v {
                missing(key, v, current.globals.get(key).and_then(Option::as_ref), &mut out);
            }
        }
        out
    }
}

/// The parts of `want` (at `key`) that `have` lacks.
pub fn missing(key: &str, want: &Value, have: Option<&Value>, out: &mut Vec<(String, Value)>) {
    match (want, have) {
        (_, None) => out.push((key.to_string(), want.clone())),
        (Value::Struct(w), Some(Value::Struct(h))) => {
            for (k, v) in w {
                missing(&format!("{}/{k}", key.trim_end_matches('/')), v, h.get(k), out);
            }
        }
        _ => {}
    }
}

/// The node's full name as rosrust will resolve it (`__ns:=`, `ROS_NAMESPACE`, `__name:=`).
pub fn full_name(default: &str) -> String {
    let ns = rosrust::api::resolve::namespace();
    let ns = ns.trim_end_matches('/');
    let name = rosrust::api::resolve::name(default);
    if ns.is_empty() || ns.starts_with('/') {
        format!("{ns}/{name}")
    } else {
        format!("/{ns}/{name}")
    }
}

/// The few libc calls the supervisor needs (std links libc already; no extra crate).
mod sys {
    use std::os::raw::{c_int, c_ulong};

    // Linux numbering (the same on x86 and ARM).
    pub const SIGHUP: c_int = 1;
    pub const SIGINT: c_int = 2;
    pub const SIGTERM: c_int = 15;
    #[cfg(target_os = "linux")]
    pub const SIGKILL: c_int = 9;
    #[cfg(target_os = "linux")]
    pub const PR_SET_PDEATHSIG: c_int = 1;

    extern "C" {
        pub fn signal(sig: c_int, handler: usize) -> usize;
        pub fn kill(pid: i32, sig: c_int) -> c_int;
        #[cfg(target_os = "linux")]
        pub fn prctl(option: c_int, arg2: c_ulong, arg3: c_ulong, arg4: c_ulong, arg5: c_ulong) -> c_int;
    }
}

static SIGNAL: AtomicI32 = AtomicI32::new(0);
static SIGNALS: AtomicUsize = AtomicUsize::new(0);

extern "C" fn on_signal(sig: std::os::raw::c_int) {
    SIGNAL.store(sig, Ordering::SeqCst);
    SIGNALS.fetch_add(1, Ordering::SeqCst);
}

fn install_signal_handlers() {
    for sig in [sys::SIGINT, sys::SIGTERM, sys::SIGHUP] {
        // SAFETY: the handler only stores to atomics, which is async-signal-safe.
        unsafe {
            sys::signal(sig, on_signal as extern "C" fn(std::os::raw::c_int) as usize);
        }
    }
}

fn send(child: &Child, sig: std::os::raw::c_int) {
    // SAFETY: kill(2) on our own child's pid (not yet reaped: we hold the Child).
    unsafe {
        sys::kill(child.id() as i32, sig);
    }
}

/// The supervisor's process-level state.
struct Supervisor {
    name: String,
    master: String,
    caller: String,
    period: Duration,
    timeout: Duration,
    watch: Watch,
    worker: Option<Child>,
    restarts: u32,
    last_reason: String,
    started: Instant,
}

fn say(name: &str, msg: &str) {
    eprintln!("[supervisor {name}] {msg}");
}

impl Supervisor {
    fn log(&self, msg: &str) {
        say(&self.name, msg);
    }

    fn call(&self, uri: &str, method: &str, args: &[Value]) -> Result<Value, RpcError> {
        let mut params = vec![Value::String(self.caller.clone())];
        params.extend_from_slice(args);
        xmlrpc::ros_call(uri, method, &params, self.timeout)
    }

    fn read_param(&self, key: &str) -> Result<Option<Value>, RpcError> {
        match self.call(&self.master, "getParam", &[key.into()]) {
            Ok(v) => Ok(Some(v)),
            Err(RpcError::Ros(..)) => Ok(None),
            Err(e) => Err(e),
        }
    }

    fn read_params(&self) -> Result<Option<Params>, RpcError> {
        let mut p = Params { private: None, globals: BTreeMap::new() };
        match self.read_param(&self.name) {
            Ok(v) => p.private = v,
            Err(e @ RpcError::Unreachable(_)) => return Err(e),
            Err(_) => return Ok(None),
        }
        for g in GLOBALS {
            match self.read_param(g) {
                Ok(v) => {
                    p.globals.insert(g.to_string(), v);
                }
                Err(e @ RpcError::Unreachable(_)) => return Err(e),
                Err(_) => return Ok(None),
            }
        }
        Ok(Some(p))
    }

    fn observe(&self) -> Observation {
        let params = match self.read_params() {
            Ok(p) => p,
            Err(_) => return Observation::Unreachable,
        };
        let pid = match self.call(&self.master, "getPid", &[]) {
            Ok(Value::Int(pid)) => pid,
            _ => return Observation::Unreachable,
        };
        let node = match self.call(&self.master, "lookupNode", &[self.name.as_str().into()]) {
            Ok(Value::String(uri)) => {
                if self.watch.worker_uri() == Some(uri.as_str()) {
                    Registration::Ours(uri)
                } else {
                    let worker = self.worker.as_ref().map(|c| c.id() as i32);
                    match self.call(&uri, "getPid", &[]) {
                        Ok(Value::Int(p)) if Some(p) == worker => Registration::Ours(uri),
                        // An unreachable slave is a stale registration (a dead or deaf process).
                        Err(RpcError::Unreachable(_)) => Registration::Absent,
                        _ => Registration::Other(uri),
                    }
                }
            }
            Err(RpcError::Unreachable(_)) => return Observation::Unreachable,
            _ => Registration::Absent,
        };
        Observation::Master { pid, node, params }
    }

    fn spawn(&mut self) -> std::io::Result<()> {
        let exe = std::env::current_exe()?;
        let mut cmd = Command::new(exe);
        cmd.args(std::env::args_os().skip(1))
            .env(WORKER_ENV, std::process::id().to_string())
            .env(RESTARTS_ENV, self.restarts.to_string())
            .env(REASON_ENV, &self.last_reason);
        {
            use std::os::unix::process::CommandExt;
            cmd.process_group(0);
            #[cfg(target_os = "linux")]
            // SAFETY: prctl is async-signal-safe; the closure allocates nothing.
            unsafe {
                cmd.pre_exec(|| {
                    // The worker dies with the supervisor (even a SIGKILLed one): an orphan left running
                    // would save its tables while its respawned successor saves them too.
                    sys::prctl(sys::PR_SET_PDEATHSIG, sys::SIGKILL as std::os::raw::c_ulong, 0, 0, 0);
                    Ok(())
                });
            }
        }
        let child = cmd.spawn()?;
        self.log(&format!("worker started (pid {})", child.id()));
        self.worker = Some(child);
        self.watch.spawned();
        Ok(())
    }

    /// Stops the worker: SIGINT, then SIGTERM after `grace`, then SIGKILL 2 s later.
    /// Returns its status and whether a stop signal for the supervisor came meanwhile.
    fn stop_worker(&mut self, grace: Duration) -> Option<ExitStatus> {
        let child = self.worker.as_mut()?;
        send(child, sys::SIGINT);
        let start = Instant::now();
        let mut termed = false;
        loop {
            if let Ok(Some(s)) = child.try_wait() {
                self.worker = None;
                return Some(s);
            }
            if !termed && start.elapsed() > grace {
                say(&self.name, &format!("the worker did not stop within {grace:?} of SIGINT: SIGTERM"));
                send(child, sys::SIGTERM);
                termed = true;
            }
            if start.elapsed() > grace + Duration::from_secs(2) {
                say(&self.name, "the worker did not stop: SIGKILL");
                let _ = child.kill();
                let s = child.wait().ok();
                self.worker = None;
                return s;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    fn restore(&self) {
        let current = match self.read_params() {
            Ok(Some(p)) => p,
            Ok(None) | Err(_) => {
                self.log("cannot read the new master's parameters: restoring the whole snapshot");
                Params::default()
            }
        };
        let plan = self.watch.restore_plan(&self.name, &current);
        for (key, value) in &plan {
            if let Err(e) = self.call(&self.master, "setParam", &[key.as_str().into(), value.clone()]) {
                self.log(&format!("cannot restore {key}: {e}"));
            }
        }
        if !plan.is_empty() {
            let keys: Vec<&str> = plan.iter().map(|(k, _)| k.as_str()).collect();
            self.log(&format!("restored {} parameter(s) on the new master: {}", plan.len(), keys.join(", ")));
        }
    }
}

fn exit_code(s: ExitStatus) -> i32 {
    use std::os::unix::process::ExitStatusExt;
    match (s.code(), s.signal()) {
        (Some(c), _) => c,
        (None, Some(sig)) => 128 + sig,
        _ => 1,
    }
}

/// Runs the supervisor of node `default_name` until the worker exits or a signal stops it;
/// returns the exit code for the process.
pub fn supervise(default_name: &str) -> i32 {
    install_signal_handlers();
    let name = full_name(default_name);
    let master = rosrust::api::resolve::master();
    let period = std::env::var(PERIOD_ENV)
        .ok()
        .and_then(|s| s.parse::<f64>().ok())
        .filter(|p| p.is_finite() && *p >= 0.05 && *p <= 60.0)
        .unwrap_or(0.5);
    let mut s = Supervisor {
        caller: format!("{name}_supervisor"),
        name,
        master,
        period: Duration::from_secs_f64(period),
        timeout: Duration::from_secs_f64(period.clamp(0.5, 2.0)),
        watch: Watch::new(),
        worker: None,
        restarts: 0,
        last_reason: String::new(),
        started: Instant::now(),
    };
    s.log(&format!("supervising {} on {} (poll every {period} s)", s.name, s.master));
    let mut events = Vec::new();
    let mut next_poll = Instant::now();
    let mut waiting_said = Instant::now() - Duration::from_secs(60);
    let mut stop_since: Option<(Instant, usize)> = None;
    loop {
        let signals = SIGNALS.load(Ordering::SeqCst);
        if signals > 0 {
            let Some(child) = s.worker.as_mut() else {
                s.log("stopped before the worker started");
                return 0;
            };
            match stop_since {
                None => {
                    send(child, sys::SIGINT);
                    stop_since = Some((Instant::now(), signals));
                    let sig = SIGNAL.load(Ordering::SeqCst);
                    say(&s.name, &format!("signal {sig}: stopping the worker (SIGINT)"));
                }
                Some((_, seen)) if signals > seen => {
                    send(child, sys::SIGTERM);
                    stop_since = stop_since.map(|(t, _)| (t, signals));
                }
                Some((t, _)) if t.elapsed() > Duration::from_secs(12) => {
                    let _ = child.kill();
                    say(&s.name, "the worker did not stop within 12 s: SIGKILL");
                }
                _ => {}
            }
        }
        if let Some(child) = s.worker.as_mut() {
            if let Ok(Some(status)) = child.try_wait() {
                s.worker = None;
                if stop_since.is_some() {
                    use std::os::unix::process::ExitStatusExt;
                    // Died of the signal we forwarded: a clean stop.
                    let code = match status.signal() {
                        Some(sys::SIGINT | sys::SIGTERM) => 0,
                        _ => exit_code(status),
                    };
                    return code;
                }
                s.log(&format!("the worker exited by itself ({status}): exiting with its status"));
                return exit_code(status);
            }
        }
        if stop_since.is_none() && Instant::now() >= next_poll {
            next_poll = Instant::now() + s.period;
            let obs = s.observe();
            if obs == Observation::Unreachable && s.worker.is_none() && waiting_said.elapsed() > Duration::from_secs(10)
            {
                s.log(&format!("waiting for the master at {}", s.master));
                waiting_said = Instant::now();
            }
            let now = s.started.elapsed().as_secs_f64();
            events.clear();
            s.watch.handle(obs, now, &mut events);
            for e in std::mem::take(&mut events) {
                match e {
                    Event::Spawn { master_pid } => {
                        s.log(&format!("master up (pid {master_pid})"));
                        if let Err(e) = s.spawn() {
                            s.log(&format!("cannot start the worker: {e}"));
                            return 1;
                        }
                    }
                    Event::Registered { uri } => s.log(&format!("worker registered at {uri}")),
                    Event::MasterLost => {
                        s.log("master unreachable: the worker keeps running (its state and saves go on)")
                    }
                    Event::MasterBack { pid, same } => s.log(&format!(
                        "master answers again (pid {pid}{})",
                        if same { ", the same one" } else { ", a new one" }
                    )),
                    Event::NameTaken { uri } => s.log(&format!(
                        "{} is registered by another process ({uri}): not restarting the worker",
                        s.name
                    )),
                    Event::SnapshotChanged => {}
                    Event::Backoff { at, reason } => {
                        s.log(&format!("{reason}: restart in {:.1} s (the last one did not register)", at - now))
                    }
                    Event::Restart { reason } => {
                        let t0 = Instant::now();
                        s.log(&format!("{reason}: restoring parameters and restarting the worker"));
                        s.restore();
                        let status = s.stop_worker(Duration::from_secs(5));
                        if SIGNALS.load(Ordering::SeqCst) > 0 {
                            s.log("stopped during a restart");
                            return status.map_or(0, |st| if st.success() { 0 } else { exit_code(st) });
                        }
                        s.restarts += 1;
                        s.last_reason = reason;
                        if let Err(e) = s.spawn() {
                            s.log(&format!("cannot restart the worker: {e}"));
                            return 1;
                        }
                        s.log(&format!(
                            "worker stopped ({}) and restarted in {:.2} s",
                            status.map_or("?".into(), |st| st.to_string()),
                            t0.elapsed().as_secs_f64()
                        ));
                    }
                }
            }
        }
        // Signals, the worker's exit and the next poll are seen within 50 ms.
        std::thread::sleep(Duration::from_millis(50));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn st(pairs: &[(&str, Value)]) -> Value {
        Value::Struct(pairs.iter().map(|(k, v)| (k.to_string(), v.clone())).collect())
    }

    fn params(private: Option<Value>) -> Option<Params> {
        Some(Params { private, globals: BTreeMap::new() })
    }

    fn up(pid: i32, node: Registration, p: Option<Params>) -> Observation {
        Observation::Master { pid, node, params: p }
    }

    fn ours() -> Registration {
        Registration::Ours("http://localhost:1/".into())
    }

    fn run(w: &mut Watch, obs: Observation, now: f64) -> Vec<Event> {
        let mut ev = vec![];
        w.handle(obs, now, &mut ev);
        ev
    }

    fn started() -> Watch {
        let mut w = Watch::new();
        let p = params(Some(st(&[("rate", Value::Double(2.0))])));
        assert_eq!(run(&mut w, up(10, Registration::Absent, p.clone()), 0.0), [Event::Spawn { master_pid: 10 }]);
        w.spawned();
        assert_eq!(run(&mut w, up(10, ours(), p), 0.5), [Event::Registered { uri: "http://localhost:1/".into() }]);
        assert!(w.is_running());
        w
    }

    #[test]
    fn waits_for_a_master_then_spawns_once() {
        let mut w = Watch::new();
        assert!(run(&mut w, Observation::Unreachable, 0.0).is_empty());
        assert!(run(&mut w, Observation::Unreachable, 1.0).is_empty());
        assert_eq!(run(&mut w, up(3, Registration::Absent, None), 2.0), [Event::Spawn { master_pid: 3 }]);
        w.spawned();
        // Not registered yet: no restart while it starts.
        assert!(run(&mut w, up(3, Registration::Absent, None), 2.5).is_empty());
        assert!(run(&mut w, up(3, Registration::Absent, None), 30.0).is_empty());
    }

    #[test]
    fn a_new_master_pid_restarts_the_worker_and_the_snapshot_survives() {
        let mut w = started();
        let ev = run(&mut w, up(11, Registration::Absent, params(None)), 1.0);
        assert_eq!(ev, [Event::Restart { reason: "a new master (pid 11, was 10)".into() }]);
        // The empty params of the new master did not replace the snapshot.
        assert_eq!(w.snapshot().private, Some(st(&[("rate", Value::Double(2.0))])));
        let plan = w.restore_plan("/miro/battery_learner", &Params::default());
        assert_eq!(plan, [("/miro/battery_learner".to_string(), st(&[("rate", Value::Double(2.0))]))]);
        // Nothing happens until it is spawned again.
        assert!(run(&mut w, up(11, Registration::Absent, params(None)), 1.2).is_empty());
        w.spawned();
        let ev = run(&mut w, up(11, ours(), params(Some(st(&[("rate", Value::Double(2.0))])))), 2.0);
        assert_eq!(ev, [Event::Registered { uri: "http://localhost:1/".into() }]);
    }

    #[test]
    fn a_master_that_went_away_and_came_back_the_same_changes_nothing() {
        let mut w = started();
        assert_eq!(run(&mut w, Observation::Unreachable, 1.0), [Event::MasterLost]);
        assert!(run(&mut w, Observation::Unreachable, 1.5).is_empty(), "MasterLost once");
        assert_eq!(run(&mut w, up(10, ours(), None), 9.0), [Event::MasterBack { pid: 10, same: true }]);
        assert!(w.is_running());
    }

    #[test]
    fn down_then_a_new_master_restarts() {
        let mut w = started();
        run(&mut w, Observation::Unreachable, 1.0);
        let ev = run(&mut w, up(12, Registration::Absent, params(None)), 5.0);
        assert_eq!(
            ev,
            [
                Event::MasterBack { pid: 12, same: false },
                Event::Restart { reason: "a new master (pid 12, was 10)".into() }
            ]
        );
    }

    #[test]
    fn the_same_master_forgetting_the_node_restarts_it() {
        let mut w = started();
        let ev = run(&mut w, up(10, Registration::Absent, None), 1.0);
        assert_eq!(ev, [Event::Restart { reason: "the master no longer knows the node".into() }]);
    }

    #[test]
    fn another_process_with_the_name_is_reported_once_and_not_fought() {
        let mut w = started();
        let other = Registration::Other("http://localhost:2/".into());
        assert_eq!(
            run(&mut w, up(10, other.clone(), None), 1.0),
            [Event::NameTaken { uri: "http://localhost:2/".into() }]
        );
        assert!(run(&mut w, up(10, other, None), 1.5).is_empty());
    }

    #[test]
    fn snapshot_follows_param_changes_on_the_same_master() {
        let mut w = started();
        let p = params(Some(st(&[("rate", Value::Double(3.0))])));
        assert_eq!(run(&mut w, up(10, ours(), p), 1.0), [Event::SnapshotChanged]);
        assert_eq!(w.snapshot().private, Some(st(&[("rate", Value::Double(3.0))])));
    }

    #[test]
    fn restarts_whose_worker_never_registers_back_off() {
        let mut w = started();
        let mut restarts = vec![];
        let mut pid = 20;
        let mut t = 1.0;
        // A master that restarts every 0.5 s: the worker never gets to register.
        while t < 40.0 {
            pid += 1;
            for e in run(&mut w, up(pid, Registration::Absent, None), t) {
                if let Event::Restart { .. } = e {
                    restarts.push(t);
                    w.spawned();
                }
            }
            t += 0.5;
        }
        let gaps: Vec<f64> = restarts.windows(2).map(|p| p[1] - p[0]).collect();
        assert!(gaps.windows(2).all(|g| g[1] >= g[0]), "gaps never shrink: {gaps:?}");
        assert!(gaps.iter().all(|g| *g <= w.max_backoff + 0.5), "{gaps:?}");
        assert!(restarts.len() < 12, "{} restarts in 40 s: no backoff", restarts.len());
        // The restart still waiting happens once its delay is over, and not twice.
        let p = pid;
        let mut late = 0;
        for _ in 0..80 {
            t += 0.5;
            for e in run(&mut w, up(p, Registration::Absent, None), t) {
                if let Event::Restart { .. } = e {
                    late += 1;
                    w.spawned();
                }
            }
        }
        assert!(late <= 1, "{late} restarts for one master");
        // Once a worker registers, the next restart is immediate again.
        w.spawned();
        run(&mut w, up(p, ours(), None), t);
        let ev = run(&mut w, up(p + 1, Registration::Absent, None), t + 0.1);
        assert!(matches!(ev[..], [Event::Restart { .. }]), "{ev:?}");
    }

    #[test]
    fn a_waiting_restart_is_dropped_when_the_worker_registers_after_all() {
        let mut w = started();
        run(&mut w, up(11, Registration::Absent, None), 1.0);
        w.spawned();
        // The restarted worker has not registered when yet another master appears: back off.
        let ev = run(&mut w, up(12, Registration::Absent, None), 1.5);
        assert!(matches!(ev[..], [Event::Backoff { .. }]), "{ev:?}");
        // Its init was still retrying and reached master 12: no restart needed.
        let ev = run(&mut w, up(12, ours(), None), 1.8);
        assert_eq!(ev, [Event::Registered { uri: "http://localhost:1/".into() }]);
        assert!(run(&mut w, up(12, ours(), None), 5.0).is_empty());
    }

    #[test]
    fn restore_plan_sets_only_what_is_missing() {
        let snap = st(&[
            ("a", Value::Int(1)),
            ("energy", st(&[("alpha", Value::Double(0.1)), ("gamma", Value::Double(0.9))])),
            ("robot", "miro".into()),
        ]);
        let mut w = Watch::new();
        let mut g = BTreeMap::new();
        g.insert("/use_sim_time".to_string(), Some(Value::Bool(true)));
        g.insert("/absent".to_string(), None);
        run(&mut w, up(1, Registration::Absent, Some(Params { private: Some(snap.clone()), globals: g })), 0.0);
        let have = Params {
            private: Some(st(&[("a", Value::Int(5)), ("energy", st(&[("alpha", Value::Double(0.5))]))])),
            globals: BTreeMap::new(),
        };
        let plan = w.restore_plan("/n/", &have);
        assert_eq!(
            plan,
            [
                ("/n/energy/gamma".to_string(), Value::Double(0.9)),
                ("/n/robot".to_string(), Value::String("miro".into())),
                ("/use_sim_time".to_string(), Value::Bool(true)),
            ]
        );
        let full =
            Params { private: Some(snap), globals: [("/use_sim_time".to_string(), Some(Value::Bool(false)))].into() };
        assert!(w.restore_plan("/n", &full).is_empty(), "a value already on the master is never overwritten");
    }
}
