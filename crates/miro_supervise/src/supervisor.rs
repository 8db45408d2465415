//! The supervisor's main loop: stop signals, the worker's exit, and every `period` one poll of
//! the master, whose [`Event`]s it carries out.

use std::time::{Duration, Instant};

use miro_rl_core::time::WallTime;

use crate::master::Master;
use crate::process::{self, Stop, Worker};
use crate::watch::{Event, Params, Watch};
use crate::{parse_period, say, DEFAULT_PERIOD, PERIOD_ENV};

/// A worker asked to stop (on a restart) gets this long after SIGINT before SIGTERM.
const RESTART_GRACE: Duration = Duration::from_secs(5);
/// A worker asked to stop by a signal to the supervisor gets this long before SIGKILL.
const STOP_GRACE: Duration = Duration::from_secs(12);
/// Signals, the worker's exit and the next poll are seen within this.
const TICK: Duration = Duration::from_millis(50);

/// The supervisor's process-level state.
struct Supervisor {
    master: Master,
    watch: Watch,
    worker: Option<Worker>,
    restarts: u32,
    last_reason: String,
}

impl Supervisor {
    fn log(&self, msg: &str) {
        say(&self.master.name, msg);
    }

    fn spawn(&mut self) -> std::io::Result<()> {
        let worker = Worker::spawn(self.restarts, &self.last_reason)?;
        self.log(&format!("worker started (pid {})", worker.pid()));
        self.worker = Some(worker);
        self.watch.spawned();
        Ok(())
    }

    /// Puts back on the (new) master what it lacks of the snapshot.
    fn restore(&self) {
        let current = match self.master.read_params() {
            Ok(Some(p)) => p,
            Ok(None) | Err(_) => {
                self.log("cannot read the new master's parameters: restoring the whole snapshot");
                Params::default()
            }
        };
        let plan = self.watch.restore_plan(&self.master.name, &current);
        for (key, e) in self.master.restore(&plan) {
            self.log(&format!("cannot restore {key}: {e}"));
        }
        if !plan.is_empty() {
            let keys: Vec<&str> = plan.iter().map(|(k, _)| k.as_str()).collect();
            self.log(&format!("restored {} parameter(s) on the new master: {}", plan.len(), keys.join(", ")));
        }
    }

    /// Carries out one event of the watch; `Some(code)` when the supervisor must exit.
    fn act(&mut self, event: Event, now: WallTime) -> Option<i32> {
        match event {
            Event::Spawn { master_pid } => {
                self.log(&format!("master up (pid {master_pid})"));
                if let Err(e) = self.spawn() {
                    self.log(&format!("cannot start the worker: {e}"));
                    return Some(1);
                }
            }
            Event::Registered { uri } => self.log(&format!("worker registered at {uri}")),
            Event::MasterLost => self.log("master unreachable: the worker keeps running (its state and saves go on)"),
            Event::MasterBack { pid, same } => self.log(&format!(
                "master answers again (pid {pid}{})",
                if same { ", the same one" } else { ", a new one" }
            )),
            Event::NameTaken { uri } => self.log(&format!(
                "{} is registered by another process ({uri}): not restarting the worker",
                self.master.name
            )),
            Event::SnapshotChanged => {}
            Event::Backoff { at, reason } => {
                self.log(&format!("{reason}: restart in {:.1} s (the last one did not register)", at - now))
            }
            Event::Restart { reason } => {
                let t0 = Instant::now();
                self.log(&format!("{reason}: restoring parameters and restarting the worker"));
                self.restore();
                let status = self.worker.take().and_then(|w| w.stop(RESTART_GRACE, &self.master.name));
                if process::signals() > 0 {
                    self.log("stopped during a restart");
                    return Some(status.map_or(0, |st| if st.success() { 0 } else { process::exit_code(st) }));
                }
                self.restarts += 1;
                self.last_reason = reason;
                if let Err(e) = self.spawn() {
                    self.log(&format!("cannot restart the worker: {e}"));
                    return Some(1);
                }
                self.log(&format!(
                    "worker stopped ({}) and restarted in {:.2} s",
                    status.map_or("?".into(), |st| st.to_string()),
                    t0.elapsed().as_secs_f64()
                ));
            }
        }
        None
    }
}

/// Runs the supervisor of node `name` (its full name) on the master at `master_uri` until the
/// worker exits or a signal stops it; returns the exit code for the process.
pub fn supervise(name: &str, master_uri: &str) -> i32 {
    process::install_signal_handlers();
    let period = match std::env::var(PERIOD_ENV) {
        Err(_) => DEFAULT_PERIOD,
        Ok(v) => parse_period(&v).unwrap_or_else(|| {
            say(name, &format!("{PERIOD_ENV}={v:?} is not 0.05 to 60 (s): polling every {DEFAULT_PERIOD} s"));
            DEFAULT_PERIOD
        }),
    };
    let timeout = Duration::from_secs_f64(period.clamp(0.5, 2.0));
    let mut s = Supervisor {
        master: Master::new(master_uri, name, timeout),
        watch: Watch::new(),
        worker: None,
        restarts: 0,
        last_reason: String::new(),
    };
    s.log(&format!("supervising {name} on {master_uri} (poll every {period} s)"));
    let started = Instant::now();
    let wall = || WallTime::from_secs(started.elapsed().as_secs_f64());
    let instant = |t: WallTime| Duration::try_from_secs_f64(t.secs()).map_or(started, |d| started + d);
    let period = Duration::from_secs_f64(period);
    let mut events = Vec::new();
    let mut next_poll = Instant::now();
    let mut waiting_said: Option<Instant> = None;
    // When the first stop signal was forwarded, and how many signals had come by then.
    let mut stop_since: Option<(Instant, usize)> = None;
    loop {
        let signals = process::signals();
        if signals > 0 {
            let Some(worker) = s.worker.as_mut() else {
                s.log("stopped before the worker started");
                return 0;
            };
            match stop_since {
                None => {
                    worker.signal(Stop::Int);
                    stop_since = Some((Instant::now(), signals));
                    s.log(&format!("signal {}: stopping the worker (SIGINT)", process::last_signal()));
                }
                Some((t, seen)) if signals > seen => {
                    worker.signal(Stop::Term);
                    stop_since = Some((t, signals));
                }
                Some((t, _)) if t.elapsed() > STOP_GRACE => {
                    worker.kill();
                    s.log(&format!("the worker did not stop within {STOP_GRACE:?}: SIGKILL"));
                }
                _ => {}
            }
        }
        if let Some(status) = s.worker.as_mut().and_then(Worker::exited) {
            s.worker = None;
            if stop_since.is_some() {
                return process::stopped_code(status);
            }
            s.log(&format!("the worker exited by itself ({status}): exiting with its status"));
            return process::exit_code(status);
        }
        if stop_since.is_none() && Instant::now() >= next_poll {
            next_poll = Instant::now() + period;
            let obs = s.master.observe(s.watch.worker_uri(), s.worker.as_ref().map(Worker::pid));
            let unreachable = obs == crate::Observation::Unreachable;
            if unreachable && s.worker.is_none() && waiting_said.is_none_or(|t| t.elapsed() > Duration::from_secs(10)) {
                s.log(&format!("waiting for the master at {master_uri}"));
                waiting_said = Some(Instant::now());
            }
            let now = wall();
            events.clear();
            s.watch.handle(obs, now, &mut events);
            for e in std::mem::take(&mut events) {
                if let Some(code) = s.act(e, now) {
                    return code;
                }
            }
            // A restart held back by the backoff is tried when it is due, not up to a period later.
            if let Some(due) = s.watch.deadline().map(instant).filter(|due| *due > Instant::now()) {
                next_poll = next_poll.min(due);
            }
        }
        std::thread::sleep(TICK);
    }
}
