//! What every node shares: private params with errors that name the key (and the config file
//! it came from), the robot name, the data folder, a monotonic clock, services, shutdown.

use std::path::PathBuf;
use std::time::Instant;

use miro_rl_core::config::{ConfigError, Validate};
use serde::de::DeserializeOwned;

/// A fatal start-up error: logged, then the node exits non-zero.
#[derive(Debug)]
pub struct StartError(pub String);

impl<E: std::fmt::Display> From<E> for StartError {
    fn from(e: E) -> Self {
        StartError(e.to_string())
    }
}

/// Starts a node: rosrust init (which fails clearly, not with a panic, when no master answers).
pub fn init(name: &str) -> Result<(), StartError> {
    rosrust::try_init(name).map_err(|e| StartError(format!("cannot reach the ROS master: {e}")))
}

/// Runs a node's body; logs a start-up error to /rosout and stderr and exits 1.
pub fn run(name: &str, body: impl FnOnce() -> Result<(), StartError>) {
    if let Err(e) = init(name).and_then(|_| body()) {
        if rosrust::is_initialized() {
            rosrust::ros_err!("{name}: {}", e.0);
            std::thread::sleep(std::time::Duration::from_millis(200)); // let /rosout take it
        }
        eprintln!("{name}: {}", e.0);
        std::process::exit(1);
    }
}

/// A typed private param, or `default` when unset. A param of the wrong type is an error
/// naming the key.
pub fn param<T: DeserializeOwned>(name: &str, default: T) -> Result<T, StartError> {
    match rosrust::param(name) {
        Some(p) if p.exists().unwrap_or(false) => {
            p.get::<T>().map_err(|e| StartError(format!("param {}: {e}", resolved(name))))
        }
        _ => Ok(default),
    }
}

/// A config section loaded by `<rosparam>` under `name` (e.g. `~energy`), validated. Errors
/// name the key and, when the launch file passes `~config_file`, the file it came from.
pub fn config_section<T: DeserializeOwned + Validate + Default>(name: &str, key: &str) -> Result<T, StartError> {
    let file: String = param("~config_file", String::new())?;
    let source = if file.is_empty() { String::new() } else { format!("{file}: ") };
    let value: T = match rosrust::param(name) {
        Some(p) if p.exists().unwrap_or(false) => {
            p.get::<T>().map_err(|e| StartError(format!("{source}key `{key}` (param {}): {e}", resolved(name))))?
        }
        _ => T::default(),
    };
    value.validate(key).map_err(|e: ConfigError| StartError(format!("{source}{e} (param {})", resolved(name))))?;
    Ok(value)
}

fn resolved(name: &str) -> String {
    match name.strip_prefix('~') {
        Some(rest) => format!("{}/{rest}", rosrust::name()),
        None => name.to_string(),
    }
}

/// `~robot`, else `$MIRO_ROBOT_NAME`, else `miro`.
pub fn robot_name() -> Result<String, StartError> {
    let env = std::env::var("MIRO_ROBOT_NAME").ok().filter(|s| !s.is_empty()).unwrap_or_else(|| "miro".into());
    let name: String = param("~robot", env)?;
    if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
        return Err(StartError(format!("robot name {name:?} is not a valid ROS name")));
    }
    Ok(name)
}

/// `~data_dir` (when set and not empty), else `$ROS_HOME/miro_rl/<robot>`, else
/// `~/.ros/miro_rl/<robot>`: one folder per robot, so robots on one master never share tables.
pub fn data_dir() -> Result<PathBuf, StartError> {
    let robot = robot_name()?;
    let default = std::env::var("ROS_HOME")
        .map(PathBuf::from)
        .or_else(|_| std::env::var("HOME").map(|h| PathBuf::from(h).join(".ros")))
        .unwrap_or_else(|_| PathBuf::from("."))
        .join("miro_rl")
        .join(robot);
    let dir: String = param("~data_dir", String::new())?;
    let dir = if dir.is_empty() { default } else { PathBuf::from(dir) };
    std::fs::create_dir_all(&dir)
        .map_err(|e| StartError(format!("cannot create data folder {}: {e}", dir.display())))?;
    Ok(dir)
}

/// Seconds since the node started: the time the sans-IO cores are driven with.
#[derive(Debug, Clone, Copy)]
pub struct Clock(Instant);

impl Clock {
    pub fn start() -> Self {
        Clock(Instant::now())
    }

    pub fn now(&self) -> f64 {
        self.0.elapsed().as_secs_f64()
    }
}

/// Calls `save` every `period` seconds (0: never) and says when one is due.
#[derive(Debug)]
pub struct SaveTimer {
    period: f64,
    last: f64,
}

impl SaveTimer {
    pub fn new(period: f64) -> Self {
        SaveTimer { period, last: 0.0 }
    }

    pub fn due(&mut self, now: f64) -> bool {
        if self.period > 0.0 && now - self.last >= self.period {
            self.last = now;
            true
        } else {
            false
        }
    }
}

/// A latched publisher.
pub fn latched<T: rosrust::Message>(topic: &str) -> Result<rosrust::Publisher<T>, StartError> {
    let mut p = rosrust::publish(topic, 10)?;
    p.set_latching(true);
    Ok(p)
}

/// `std_srvs/Trigger` response.
pub fn trigger(result: Result<String, String>) -> crate::msgs::std_srvs::TriggerRes {
    match result {
        Ok(message) => crate::msgs::std_srvs::TriggerRes { success: true, message },
        Err(message) => crate::msgs::std_srvs::TriggerRes { success: false, message },
    }
}
