//! Params: the node's one parameter struct read from `~` whole, errors that name the key and
//! the config file; the robot name and data folder.

use std::path::PathBuf;

use miro_rl_core::config::{ConfigError, Validate};
use serde::de::DeserializeOwned;

use super::NodeError;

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
