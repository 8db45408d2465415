//! What every node shares: start-up with errors that keep their cause, private params with
//! errors that name the key (and the config file it came from), the robot name, the data folder,
//! the two clocks (ROS time and a monotonic one, see below), and the two things every callback
//! does: take the node's state ([`Shared`]) and publish ([`Topic`]).
//!
//! Time, in one place:
//! - **ROS time** ([`ros_time`], [`input_stamp`]) drives everything a node decides or learns: it is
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
use std::path::PathBuf;
use std::time::Duration;

use miro_rl_core::error::Chain;

mod clock;
mod params;
mod shared;
mod topic;

pub use clock::*;
pub use params::*;
pub use shared::*;
pub use topic::*;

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
