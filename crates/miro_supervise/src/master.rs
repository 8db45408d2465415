//! The ROS master API as the supervisor uses it: one poll ([`Master::observe`]), and putting a
//! snapshot of params back ([`Master::restore`]).

use std::collections::BTreeMap;
use std::time::Duration;

use crate::watch::{Observation, Params, Registration};
use crate::xmlrpc::{self, Error, Value};

/// Global parameters the nodes read, restored with the private ones.
pub const GLOBALS: &[&str] = &["/use_sim_time"];

/// A master at `uri`, seen on behalf of node `name`.
#[derive(Debug, Clone)]
pub struct Master {
    pub uri: String,
    /// The node's full name (`/ns/node`): its private params live under it.
    pub name: String,
    /// Who the calls say they come from (`<name>_supervisor`).
    pub caller: String,
    /// For the connection and for each read and write of a call.
    pub timeout: Duration,
}

impl Master {
    pub fn new(uri: &str, name: &str, timeout: Duration) -> Self {
        Master { uri: uri.to_string(), name: name.to_string(), caller: format!("{name}_supervisor"), timeout }
    }

    /// A ROS API call on `uri` (the master, or a node's slave API).
    fn call(&self, uri: &str, method: &str, args: &[Value]) -> Result<Value, Error> {
        let mut params = vec![Value::String(self.caller.clone())];
        params.extend_from_slice(args);
        xmlrpc::ros_call(uri, method, &params, self.timeout)
    }

    fn read_param(&self, key: &str) -> Result<Option<Value>, Error> {
        match self.call(&self.uri, "getParam", &[key.into()]) {
            Ok(v) => Ok(Some(v)),
            Err(Error::Ros(..)) => Ok(None),
            Err(e) => Err(e),
        }
    }

    /// The node's private params and [`GLOBALS`]; `Ok(None)` when an answer was not as expected.
    pub fn read_params(&self) -> Result<Option<Params>, Error> {
        let mut p = Params { private: None, globals: BTreeMap::new() };
        match self.read_param(&self.name) {
            Ok(v) => p.private = v,
            Err(e @ Error::Unreachable(_)) => return Err(e),
            Err(_) => return Ok(None),
        }
        for g in GLOBALS {
            match self.read_param(g) {
                Ok(v) => {
                    p.globals.insert(g.to_string(), v);
                }
                Err(e @ Error::Unreachable(_)) => return Err(e),
                Err(_) => return Ok(None),
            }
        }
        Ok(Some(p))
    }

    /// One poll: the params (read *before* the pid, see [`Observation`]), the master's pid, and
    /// who holds the node's name: `known_uri` is where the worker registered last, `worker` its
    /// pid (a slave API at another URI is ours if its pid is the worker's).
    pub fn observe(&self, known_uri: Option<&str>, worker: Option<u32>) -> Observation {
        let params = match self.read_params() {
            Ok(p) => p,
            Err(_) => return Observation::Unreachable,
        };
        let pid = match self.call(&self.uri, "getPid", &[]) {
            Ok(Value::Int(pid)) => pid,
            _ => return Observation::Unreachable,
        };
        let node = match self.call(&self.uri, "lookupNode", &[self.name.as_str().into()]) {
            Ok(Value::String(uri)) => {
                if known_uri == Some(uri.as_str()) {
                    Registration::Ours(uri)
                } else {
                    let worker = worker.map(|p| p as i32);
                    match self.call(&uri, "getPid", &[]) {
                        Ok(Value::Int(p)) if Some(p) == worker => Registration::Ours(uri),
                        // An unreachable slave is a stale registration (a dead or deaf process).
                        Err(Error::Unreachable(_)) => Registration::Absent,
                        _ => Registration::Other(uri),
                    }
                }
            }
            Err(Error::Unreachable(_)) => return Observation::Unreachable,
            _ => Registration::Absent,
        };
        Observation::Master { pid, node, params }
    }

    /// Sets each `(key, value)` of `plan`; returns the keys that could not be set, with why.
    pub fn restore(&self, plan: &[(String, Value)]) -> Vec<(String, Error)> {
        plan.iter()
            .filter_map(|(key, value)| {
                self.call(&self.uri, "setParam", &[key.as_str().into(), value.clone()]).err().map(|e| (key.clone(), e))
            })
            .collect()
    }
}
