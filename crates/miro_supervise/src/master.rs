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

#[cfg(test)]
mod tests {
    use std::io::{Read, Write};
    use std::net::TcpListener;
    use std::sync::{Arc, Mutex};

    use super::*;
    use crate::xmlrpc::encode_call;

    /// A ROS API answer `[code, "msg", value]` as an HTTP response.
    fn answer(code: i32, value: Value) -> String {
        let call = encode_call("r", &[Value::Array(vec![Value::Int(code), "msg".into(), value])]).unwrap();
        let start = call.find("<params>").unwrap();
        let end = call.rfind("</params>").unwrap() + "</params>".len();
        let body = format!("<methodResponse>{}</methodResponse>", &call[start..end]);
        format!("HTTP/1.0 200 OK\r\nContent-Type: text/xml\r\nContent-Length: {}\r\n\r\n{body}", body.len())
    }

    /// A fake XML-RPC peer: `reply(method, request)` gives `(code, value)` for each call; every call
    /// is recorded (`method request`). Serves until the test process ends.
    fn peer(reply: impl Fn(&str, &str) -> (i32, Value) + Send + 'static) -> (String, Arc<Mutex<Vec<String>>>) {
        let listener = TcpListener::bind("127.0.0.1:0").unwrap();
        let uri = format!("http://{}/", listener.local_addr().unwrap());
        let calls = Arc::new(Mutex::new(vec![]));
        let log = calls.clone();
        std::thread::spawn(move || {
            for stream in listener.incoming() {
                let Ok(mut s) = stream else { return };
                let mut got = Vec::new();
                let mut buf = [0u8; 4096];
                while !String::from_utf8_lossy(&got).contains("</methodCall>") {
                    match s.read(&mut buf) {
                        Ok(0) | Err(_) => break,
                        Ok(n) => got.extend_from_slice(&buf[..n]),
                    }
                }
                let req = String::from_utf8_lossy(&got).into_owned();
                let method = req.split("<methodName>").nth(1).and_then(|r| r.split('<').next()).unwrap_or("");
                log.lock().unwrap().push(format!("{method} {req}"));
                let (code, value) = reply(method, &req);
                let _ = s.write_all(answer(code, value).as_bytes());
            }
        });
        (uri, calls)
    }

    fn private() -> Value {
        Value::Struct([("rate".to_string(), Value::Double(2.0))].into())
    }

    /// A master of pid 7 that has the node's private params, no `/use_sim_time`, and the node
    /// registered at `slave` (or not at all).
    fn master(slave: Option<String>) -> (String, Arc<Mutex<Vec<String>>>) {
        peer(move |method, req| match method {
            "getParam" if req.contains("/use_sim_time") => (-1, Value::Int(0)),
            "getParam" => (1, private()),
            "getPid" => (1, Value::Int(7)),
            "lookupNode" => match &slave {
                Some(uri) => (1, Value::String(uri.clone())),
                None => (-1, "".into()),
            },
            "setParam" => (1, Value::Int(0)),
            _ => (-1, Value::Int(0)),
        })
    }

    fn slave(pid: i32) -> String {
        peer(move |_, _| (1, Value::Int(pid))).0
    }

    fn at(uri: &str) -> Master {
        Master::new(uri, "/miro/battery_learner", Duration::from_secs(5))
    }

    fn params() -> Option<Params> {
        Some(Params { private: Some(private()), globals: [("/use_sim_time".to_string(), None)].into() })
    }

    #[test]
    fn one_poll_reads_params_pid_and_who_holds_the_name() {
        let worker = slave(4242);
        let (uri, calls) = master(Some(worker.clone()));
        let obs = at(&uri).observe(None, Some(4242));
        assert_eq!(obs, Observation::Master { pid: 7, node: Registration::Ours(worker.clone()), params: params() });
        let calls: Vec<String> = calls.lock().unwrap().iter().map(|c| c.split(' ').next().unwrap().into()).collect();
        // The params before the pid (see Observation).
        assert_eq!(calls, ["getParam", "getParam", "getPid", "lookupNode"]);
        // Where the worker registered last: no question to its slave API.
        let obs = at(&uri).observe(Some(&worker), None);
        assert!(matches!(obs, Observation::Master { node: Registration::Ours(_), .. }), "{obs:?}");
    }

    #[test]
    fn another_pid_at_the_name_is_another_process_and_a_deaf_one_is_stale() {
        let other = slave(99);
        let (uri, _) = master(Some(other.clone()));
        let obs = at(&uri).observe(None, Some(4242));
        assert!(matches!(&obs, Observation::Master { node: Registration::Other(u), .. } if *u == other), "{obs:?}");
        let port = TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port();
        let (uri, _) = master(Some(format!("http://127.0.0.1:{port}/")));
        let obs = at(&uri).observe(None, Some(4242));
        assert!(matches!(obs, Observation::Master { node: Registration::Absent, .. }), "{obs:?}");
        let (uri, _) = master(None);
        let obs = at(&uri).observe(None, Some(4242));
        assert!(matches!(obs, Observation::Master { pid: 7, node: Registration::Absent, .. }), "{obs:?}");
    }

    #[test]
    fn no_master_is_unreachable() {
        let port = TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port();
        let m = Master::new(&format!("http://127.0.0.1:{port}/"), "/n", Duration::from_millis(300));
        assert_eq!(m.observe(None, None), Observation::Unreachable);
        assert!(matches!(m.read_params(), Err(Error::Unreachable(_))));
    }

    #[test]
    fn a_restore_sets_each_key_and_names_those_that_failed() {
        let (uri, calls) = peer(|_, req| if req.contains("/n/bad") { (-1, Value::Int(0)) } else { (1, Value::Int(0)) });
        let m = Master::new(&uri, "/n", Duration::from_secs(5));
        let plan = [("/n/rate".to_string(), Value::Double(2.0)), ("/n/bad".to_string(), Value::Int(1))];
        let failed = m.restore(&plan);
        assert_eq!(failed, [("/n/bad".to_string(), Error::Ros(-1, "msg".into()))]);
        let calls = calls.lock().unwrap();
        assert_eq!(calls.len(), 2);
        assert!(
            calls[0].starts_with("setParam ") && calls[0].contains("/n/rate") && calls[0].contains("/n_supervisor")
        );
    }
}
