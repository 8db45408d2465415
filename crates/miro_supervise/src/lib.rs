//! Surviving a restart of the ROS master. rosrust registers a node once, at init, and can be
//! initialised once per process: after a new master appears nothing of the node is registered
//! and its parameters are gone. So each node binary, started normally, becomes a small
//! supervisor, not a ROS node itself, that
//!
//! 1. waits for the master, then starts the real node (the *worker*: the same executable and
//!    arguments, with [`WORKER_ENV`] set) in a process group of its own ([`process`]);
//! 2. polls the master over plain XML-RPC ([`xmlrpc`], [`master`]) every `period`: its pid,
//!    whether the worker's name is registered (by the worker: its slave API's pid must be the
//!    worker's), and the node's private parameters (`/<ns>/<node>/...`) plus a few globals, which
//!    it keeps as a snapshot;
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
//! This crate needs no ROS installation: the node (which has rosrust) resolves its name and the
//! master's URI and passes them in.

pub mod master;
pub mod process;
mod supervisor;
pub mod watch;
pub mod xmlrpc;

pub use supervisor::supervise;
pub use watch::{missing, Event, Observation, Params, Registration, Watch};

/// Set in the worker's environment (to the supervisor's pid).
pub const WORKER_ENV: &str = "MIRO_RL_WORKER";
/// `0` (or `false`, `off`, `no`): no supervisor.
pub const SUPERVISE_ENV: &str = "MIRO_RL_SUPERVISE";
/// Seconds between two polls of the master (default 0.5).
pub const PERIOD_ENV: &str = "MIRO_RL_SUPERVISE_PERIOD";
/// Set in a restarted worker's environment: how many times it was restarted, and why.
pub const RESTARTS_ENV: &str = "MIRO_RL_WORKER_RESTARTS";
pub const REASON_ENV: &str = "MIRO_RL_WORKER_REASON";

/// Whether this process runs as the worker of a supervisor.
pub fn is_worker() -> bool {
    std::env::var_os(WORKER_ENV).is_some()
}

/// Whether supervision is turned off by `value` of [`SUPERVISE_ENV`].
fn off(value: &str) -> bool {
    matches!(value.to_ascii_lowercase().as_str(), "0" | "false" | "off" | "no")
}

/// Whether a node started now should become a supervisor.
pub fn enabled() -> bool {
    !is_worker() && !off(&std::env::var(SUPERVISE_ENV).unwrap_or_default())
}

/// In a restarted worker: how many times it was restarted and why (`None` in a first start).
pub fn restarted() -> Option<(u32, String)> {
    let restarts: u32 = std::env::var(RESTARTS_ENV).ok().and_then(|s| s.parse().ok()).unwrap_or(0);
    (restarts > 0).then(|| (restarts, std::env::var(REASON_ENV).unwrap_or_default()))
}

/// The first thing a node's `main` does: unless this process is a worker or supervision is off,
/// it becomes the supervisor of node `name` (its full name, `/ns/node`) on the master at
/// `master`, and exits with the worker's status; else it returns and the node goes on.
pub fn supervise_unless_worker(name: impl FnOnce() -> String, master: impl FnOnce() -> String) {
    if enabled() {
        std::process::exit(supervise(&name(), &master()));
    }
}

/// The poll period when [`PERIOD_ENV`] is not set, in seconds.
const DEFAULT_PERIOD: f64 = 0.5;

/// A poll period [`PERIOD_ENV`] may ask for, in seconds: 0.05 to 60.
fn parse_period(value: &str) -> Option<f64> {
    value.trim().parse::<f64>().ok().filter(|p| p.is_finite() && (0.05..=60.0).contains(p))
}

fn say(name: &str, msg: &str) {
    eprintln!("[supervisor {name}] {msg}");
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn supervise_env_words() {
        for v in ["0", "false", "OFF", "No"] {
            assert!(off(v), "{v}");
        }
        for v in ["", "1", "yes", "on", "true"] {
            assert!(!off(v), "{v}");
        }
    }

    #[test]
    fn period_env_is_bounded() {
        assert_eq!(parse_period("0.2"), Some(0.2));
        assert_eq!(parse_period("60"), Some(60.0));
        for bad in ["0.01", "61", "NaN", "inf", "x", "-1", ""] {
            assert_eq!(parse_period(bad), None, "{bad}");
        }
    }
}
