//! The master-change state machine, sans-IO: one poll of the master in ([`Observation`]),
//! [`Event`]s out, time on the monotonic clock ([`WallTime`]).

use std::collections::BTreeMap;

use miro_rl_core::time::WallTime;

use crate::xmlrpc::Value;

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
        at: WallTime,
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
    /// No restart before this time (the backoff after a restart).
    not_before: Option<WallTime>,
    pending: Option<String>,
    name_taken: bool,
    /// Seconds before the 2nd restart in a row whose worker did not register (doubling after).
    pub min_backoff: f64,
    /// The longest delay between two restarts, in seconds.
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
            not_before: None,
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

    /// When the watch wants the next observation at the latest: the time a restart held back by
    /// the backoff ([`Event::Backoff`]) becomes due; `None` when nothing waits (the regular poll
    /// period is then the caller's).
    pub fn deadline(&self) -> Option<WallTime> {
        self.pending.as_ref().and(self.not_before)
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

    fn restart(&mut self, reason: String, now: WallTime, events: &mut Vec<Event>) {
        if let Some(at) = self.not_before.filter(|at| now < *at) {
            if self.pending.is_none() {
                events.push(Event::Backoff { at, reason: reason.clone() });
            }
            self.pending = Some(reason);
            return;
        }
        self.pending = None;
        self.failures += 1;
        self.not_before = Some(now + self.backoff());
        self.phase = Phase::Restarting;
        self.worker_uri = None;
        events.push(Event::Restart { reason });
    }

    pub fn handle(&mut self, obs: Observation, now: WallTime, events: &mut Vec<Event>) {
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
                    self.not_before = None;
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
        w.handle(obs, WallTime::from_secs(now), &mut ev);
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
        // The first restart (at 1.0) did not register yet: the next waits min_backoff after it.
        assert!(matches!(&ev[..], [Event::Backoff { at, .. }] if *at == WallTime::from_secs(2.0)), "{ev:?}");
        assert_eq!(w.deadline(), Some(WallTime::from_secs(2.0)));
        // Its init was still retrying and reached master 12: no restart needed.
        let ev = run(&mut w, up(12, ours(), None), 1.8);
        assert_eq!(ev, [Event::Registered { uri: "http://localhost:1/".into() }]);
        assert_eq!(w.deadline(), None, "nothing waits any more");
        assert!(run(&mut w, up(12, ours(), None), 5.0).is_empty());
    }

    #[test]
    fn a_held_back_restart_happens_at_its_deadline() {
        let mut w = started();
        assert_eq!(w.deadline(), None);
        run(&mut w, up(11, Registration::Absent, None), 1.0);
        w.spawned();
        let ev = run(&mut w, up(12, Registration::Absent, None), 1.2);
        assert!(matches!(ev[..], [Event::Backoff { .. }]), "{ev:?}");
        let at = w.deadline().expect("a restart waits");
        assert!(run(&mut w, up(12, Registration::Absent, None), at.secs() - 0.01).is_empty(), "not before");
        let ev = run(&mut w, up(12, Registration::Absent, None), at.secs());
        assert_eq!(ev, [Event::Restart { reason: "a new master (pid 12, was 11)".into() }]);
        assert_eq!(w.deadline(), None);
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
