//! The node side of the supervisor ([`miro_supervise`], which needs no ROS): what only rosrust
//! knows (the node's full name, the master's URI) is resolved here and handed to it, and the
//! worker's rosrust init retries while its master may still be restarting.

use std::time::{Duration, Instant};

/// The first thing a node's `main` does (in [`crate::common::run`]): unless this process is a
/// worker or supervision is off (`MIRO_RL_SUPERVISE=0`), it becomes the supervisor of node
/// `default_name` and never returns.
pub fn supervise_unless_worker(default_name: &str) {
    miro_supervise::supervise_unless_worker(|| full_name(default_name), rosrust::api::resolve::master);
}

/// How long a worker retries rosrust init: the supervisor started it because a master
/// answered, but that master may be restarting under it.
const INIT_RETRY: Duration = Duration::from_secs(30);

/// rosrust init. A worker retries for up to [`INIT_RETRY`], and says in /rosout when it is a
/// restart.
pub fn try_init(name: &str) -> Result<(), rosrust::error::Error> {
    let start = Instant::now();
    loop {
        match rosrust::try_init(name) {
            Ok(()) => break,
            Err(e) if !miro_supervise::is_worker() || start.elapsed() > INIT_RETRY => return Err(e),
            Err(_) => std::thread::sleep(Duration::from_millis(100)),
        }
    }
    if let Some((restarts, reason)) = miro_supervise::restarted() {
        rosrust::ros_warn!("restarted by its supervisor ({reason}; restart {restarts}): registered again");
    }
    Ok(())
}

/// The node's full name as rosrust will resolve it (`__ns:=`, `ROS_NAMESPACE`, `__name:=`).
pub fn full_name(default: &str) -> String {
    join(&rosrust::api::resolve::namespace(), &rosrust::api::resolve::name(default))
}

/// `/ns/name` from a namespace (absolute, relative or empty) and a node name.
fn join(ns: &str, name: &str) -> String {
    let ns = ns.trim_end_matches('/');
    if ns.is_empty() || ns.starts_with('/') {
        format!("{ns}/{name}")
    } else {
        format!("/{ns}/{name}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn full_names() {
        assert_eq!(join("", "battery_learner"), "/battery_learner");
        assert_eq!(join("/", "n"), "/n");
        assert_eq!(join("/miro", "n"), "/miro/n");
        assert_eq!(join("/miro/", "n"), "/miro/n");
        assert_eq!(join("miro", "n"), "/miro/n");
    }
}
