//! Harness for the fault tests (master restart, kill -9): a roscore the test owns and can kill
//! and start again on the same port, the node binaries as child processes (each in a process
//! group of its own, so the supervisor and its worker go together), the master's API over plain
//! XML-RPC, and a raw TCPROS subscriber. No rosrust init in the test process: a rosrust client
//! would itself be deaf after a master restart, and rosrust inits once per process.

#![allow(dead_code)] // not every test file uses every helper

use std::collections::{BTreeMap, BTreeSet};
use std::fs::{self, File};
use std::io::{Read, Write};
use std::net::{TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use miro_rl_nodes::supervise::xmlrpc::{self, Value};

pub const CALLER: &str = "/fault_test";
pub const RPC_TIMEOUT: Duration = Duration::from_secs(2);

/// The `roscore` executable: `$MIRO_RL_ROSCORE`, /usr/bin, PATH, /opt/ros/*/bin.
pub fn roscore_exe() -> PathBuf {
    if let Some(p) = std::env::var_os("MIRO_RL_ROSCORE") {
        return PathBuf::from(p);
    }
    let mut dirs = vec![PathBuf::from("/usr/bin")];
    dirs.extend(std::env::split_paths(&std::env::var_os("PATH").unwrap_or_default()));
    if let Ok(entries) = fs::read_dir("/opt/ros") {
        dirs.extend(entries.filter_map(|e| e.ok()).map(|e| e.path().join("bin")));
    }
    dirs.into_iter().map(|d| d.join("roscore")).find(|p| p.is_file()).expect(
        "roscore not found ($MIRO_RL_ROSCORE, /usr/bin, PATH, /opt/ros/*/bin): these tests need ROS 1 \
         (scripts/install-deps.sh)",
    )
}

pub fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0").and_then(|l| l.local_addr()).expect("a free loopback port").port()
}

pub fn scratch(test: &str) -> PathBuf {
    let stamp = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).unwrap().as_nanos();
    let dir = std::env::temp_dir().join(format!("miro_rl_{test}_{}_{stamp}", std::process::id()));
    fs::create_dir_all(&dir).unwrap();
    dir
}

/// Sends `sig` to `pid` (negative: a process group).
pub fn signal(pid: i32, sig: &str) {
    let _ = Command::new("kill")
        .args(["-s", sig, "--", &pid.to_string()])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status();
}

/// Every process below `pid`, from /proc.
pub fn descendants(pid: u32) -> Vec<u32> {
    let mut parent_of = vec![];
    for e in fs::read_dir("/proc").into_iter().flatten().flatten() {
        let Some(p) = e.file_name().to_str().and_then(|s| s.parse::<u32>().ok()) else { continue };
        let Ok(stat) = fs::read_to_string(e.path().join("stat")) else { continue };
        let ppid = stat.rsplit_once(')').and_then(|(_, rest)| rest.split_whitespace().nth(1)?.parse::<u32>().ok());
        if let Some(ppid) = ppid {
            parent_of.push((p, ppid));
        }
    }
    let mut out = vec![];
    let mut frontier = vec![pid];
    while let Some(q) = frontier.pop() {
        for &(p, pp) in &parent_of {
            if pp == q && !out.contains(&p) {
                out.push(p);
                frontier.push(p);
            }
        }
    }
    out
}

pub fn alive(pid: u32) -> bool {
    // A zombie still has /proc/PID; its state is Z.
    fs::read_to_string(format!("/proc/{pid}/stat"))
        .ok()
        .and_then(|s| s.rsplit_once(')').map(|(_, r)| !r.trim_start().starts_with('Z')))
        .unwrap_or(false)
}

/// Polls `f` every 20 ms until it returns `Some`, or `None` after `timeout`.
pub fn poll<T>(timeout: Duration, mut f: impl FnMut() -> Option<T>) -> Option<T> {
    let start = Instant::now();
    loop {
        if let Some(v) = f() {
            return Some(v);
        }
        if start.elapsed() > timeout {
            return None;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// The environment every process of a test gets.
#[derive(Clone)]
pub struct Env {
    pub dir: PathBuf,
    pub port: u16,
}

impl Env {
    pub fn new(test: &str) -> Env {
        Env { dir: scratch(test), port: free_port() }
    }

    pub fn master(&self) -> String {
        format!("http://localhost:{}/", self.port)
    }

    fn apply(&self, cmd: &mut Command) {
        let mut path = std::ffi::OsString::from("/usr/bin:");
        path.push(std::env::var_os("PATH").unwrap_or_default());
        cmd.env("ROS_MASTER_URI", self.master())
            .env("ROS_HOSTNAME", "localhost")
            .env_remove("ROS_IP")
            .env_remove("ROS_NAMESPACE")
            .env("ROS_HOME", self.dir.join("ros_home"))
            .env("ROS_LOG_DIR", self.dir.join("ros_log"))
            .env("PYENV_VERSION", "system")
            .env("PATH", path)
            .current_dir(&self.dir)
            .stdin(Stdio::null());
    }

    /// A command for `exe` with this test's ROS environment (a ROS tool such as `rosbag`).
    pub fn command(&self, exe: &str) -> Command {
        let mut cmd = Command::new(exe);
        self.apply(&mut cmd);
        cmd
    }

    pub fn call(&self, method: &str, args: &[Value]) -> Result<Value, xmlrpc::Error> {
        let mut params = vec![Value::from(CALLER)];
        params.extend_from_slice(args);
        xmlrpc::ros_call(&self.master(), method, &params, RPC_TIMEOUT)
    }

    pub fn master_pid(&self) -> Option<i32> {
        self.call("getPid", &[]).ok()?.as_i32()
    }

    pub fn set_param(&self, key: &str, v: Value) {
        self.call("setParam", &[key.into(), v]).unwrap_or_else(|e| panic!("setParam {key}: {e}"));
    }

    pub fn get_param(&self, key: &str) -> Option<Value> {
        self.call("getParam", &[key.into()]).ok()
    }

    /// Every `(kind, name)` the master lists for `node`: kind is `pub`, `sub` or `srv`.
    pub fn graph(&self) -> Option<BTreeMap<String, BTreeSet<(String, String)>>> {
        let state = self.call("getSystemState", &[]).ok()?;
        let mut out: BTreeMap<String, BTreeSet<(String, String)>> = BTreeMap::new();
        for (kind, list) in ["pub", "sub", "srv"].iter().zip(state.as_array()?) {
            for entry in list.as_array()? {
                let e = entry.as_array()?;
                let name = e.first()?.as_str()?;
                for n in e.get(1)?.as_array()? {
                    out.entry(n.as_str()?.to_string()).or_default().insert((kind.to_string(), name.to_string()));
                }
            }
        }
        Some(out)
    }

    /// The slave URIs of the publishers of `topic`.
    pub fn publishers(&self, topic: &str) -> Vec<String> {
        let Some(g) = self.graph() else { return vec![] };
        g.iter()
            .filter(|(_, set)| set.contains(&("pub".to_string(), topic.to_string())))
            .filter_map(|(node, _)| self.call("lookupNode", &[node.as_str().into()]).ok()?.as_str().map(String::from))
            .collect()
    }
}

/// A roscore the test owns.
pub struct Core {
    child: Child,
    pub pid: i32,
}

impl Core {
    /// Starts `roscore -p PORT` and waits (up to 40 s) until the master answers.
    pub fn start(env: &Env, n: usize) -> Core {
        let log = File::create(env.dir.join(format!("roscore.{n}.log"))).unwrap();
        let mut cmd = Command::new(roscore_exe());
        env.apply(&mut cmd);
        let child = cmd
            .args(["-p", &env.port.to_string()])
            .stdout(log.try_clone().unwrap())
            .stderr(log)
            .spawn()
            .expect("cannot start roscore");
        let pid = poll(Duration::from_secs(40), || env.master_pid()).unwrap_or_else(|| {
            panic!(
                "the master on port {} did not answer within 40 s (roscore.{n}.log in {})",
                env.port,
                env.dir.display()
            )
        });
        Core { child, pid }
    }

    /// kill -9 of roscore, rosmaster and rosout: the master dies as in a crash.
    pub fn kill(self) {
        drop(self);
    }
}

/// A node binary as a child process, in a process group of its own.
pub struct Node {
    pub name: String,
    pub child: Child,
    pub log: PathBuf,
    pub status: Option<ExitStatus>,
}

impl Node {
    pub fn start(env: &Env, bin: &str, ns: &str, name: &str, args: &[String], extra_env: &[(&str, &str)]) -> Node {
        use std::os::unix::process::CommandExt;
        let n = fs::read_dir(&env.dir).map(|d| d.count()).unwrap_or(0);
        let log = env.dir.join(format!("{name}.{n}.log"));
        let out = File::create(&log).unwrap();
        let mut cmd = Command::new(bin);
        env.apply(&mut cmd);
        for (k, v) in extra_env {
            cmd.env(k, v);
        }
        let child = cmd
            .arg(format!("__name:={name}"))
            .arg(format!("__ns:={ns}"))
            .args(args)
            .process_group(0)
            .stdout(out.try_clone().unwrap())
            .stderr(out)
            .spawn()
            .unwrap_or_else(|e| panic!("cannot start {bin}: {e}"));
        Node { name: name.into(), child, log, status: None }
    }

    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    pub fn log(&self) -> String {
        fs::read_to_string(&self.log).unwrap_or_default()
    }

    /// The supervisor's worker (its child), once it runs.
    pub fn worker(&self) -> Option<u32> {
        descendants(self.pid()).first().copied()
    }

    pub fn exited(&mut self) -> Option<ExitStatus> {
        if self.status.is_none() {
            self.status = self.child.try_wait().unwrap();
        }
        self.status
    }

    pub fn wait_exit(&mut self, timeout: Duration) -> Option<ExitStatus> {
        poll(timeout, || self.exited())
    }

    /// SIGINT as roslaunch sends it; the exit status, or `None` if it did not exit in `timeout`.
    pub fn interrupt(&mut self, timeout: Duration) -> Option<ExitStatus> {
        signal(self.pid() as i32, "INT");
        self.wait_exit(timeout)
    }
}

impl Drop for Core {
    fn drop(&mut self) {
        if self.child.try_wait().ok().flatten().is_none() {
            for p in descendants(self.child.id()) {
                signal(p as i32, "KILL");
            }
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

impl Drop for Node {
    fn drop(&mut self) {
        if self.exited().is_none() && self.interrupt(Duration::from_secs(10)).is_none() {
            signal(-(self.pid() as i32), "KILL");
            let _ = self.child.wait();
        }
        // The process group: a worker left behind (the supervisor was killed) goes too.
        signal(-(self.pid() as i32), "KILL");
    }
}

/// A YAML file as an XML-RPC value, as `<rosparam command="load">` puts it on the master.
/// A parameter struct from key/value pairs.
pub fn st(pairs: Vec<(&str, Value)>) -> Value {
    Value::Struct(pairs.into_iter().map(|(k, v)| (k.to_string(), v)).collect())
}

/// `b` laid over `a`: structs merged key by key, anything else replaced (as rosparam load does).
pub fn merge(a: Value, b: Value) -> Value {
    match (a, b) {
        (Value::Struct(mut a), Value::Struct(b)) => {
            for (k, v) in b {
                let merged = match a.remove(&k) {
                    Some(old) => merge(old, v),
                    None => v,
                };
                a.insert(k, merged);
            }
            Value::Struct(a)
        }
        (_, b) => b,
    }
}

pub fn yaml_value(path: &Path) -> Value {
    let text = fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let y: serde_yaml::Value = serde_yaml::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    from_yaml(&y)
}

pub fn from_yaml(y: &serde_yaml::Value) -> Value {
    use serde_yaml::Value as Y;
    match y {
        Y::Null => Value::Nil,
        Y::Bool(b) => Value::Bool(*b),
        Y::Number(n) => match n.as_i64().and_then(|i| i32::try_from(i).ok()) {
            Some(i) => Value::Int(i),
            None => Value::Double(n.as_f64().unwrap_or(f64::NAN)),
        },
        Y::String(s) => Value::String(s.clone()),
        Y::Sequence(s) => Value::Array(s.iter().map(from_yaml).collect()),
        Y::Mapping(m) => Value::Struct(
            m.iter()
                .filter(|(_, v)| !v.is_null())
                .filter_map(|(k, v)| Some((k.as_str()?.to_string(), from_yaml(v))))
                .collect(),
        ),
        Y::Tagged(t) => from_yaml(&t.value),
    }
}

/// Messages of one topic from one publisher over a raw TCPROS connection, read on a thread.
pub struct RawSub<T> {
    pub msgs: Arc<Mutex<Vec<(Instant, T)>>>,
    pub closed: Arc<Mutex<bool>>,
}

fn put_field(buf: &mut Vec<u8>, kv: &str) {
    buf.extend_from_slice(&(kv.len() as u32).to_le_bytes());
    buf.extend_from_slice(kv.as_bytes());
}

impl<T: rosrust::Message + Send + 'static> RawSub<T> {
    /// Connects to the publisher of `topic` at slave `uri`.
    pub fn connect(uri: &str, topic: &str, caller: &str) -> Option<RawSub<T>> {
        let proto = Value::Array(vec![Value::Array(vec!["TCPROS".into()])]);
        let r = xmlrpc::ros_call(uri, "requestTopic", &[caller.into(), topic.into(), proto], RPC_TIMEOUT).ok()?;
        let a = r.as_array()?;
        let (host, port) = (a.get(1)?.as_str()?, a.get(2)?.as_i32()?);
        let mut s = TcpStream::connect((host, port as u16)).ok()?;
        s.set_read_timeout(Some(Duration::from_secs(30))).ok()?;
        let mut header = vec![];
        for kv in [
            format!("callerid={caller}"),
            format!("topic={topic}"),
            format!("md5sum={}", T::md5sum()),
            format!("type={}", T::msg_type()),
        ] {
            put_field(&mut header, &kv);
        }
        let mut msg = (header.len() as u32).to_le_bytes().to_vec();
        msg.extend_from_slice(&header);
        s.write_all(&msg).ok()?;
        // The publisher's header.
        let mut len = [0u8; 4];
        s.read_exact(&mut len).ok()?;
        let mut skip = vec![0u8; u32::from_le_bytes(len) as usize];
        s.read_exact(&mut skip).ok()?;
        if String::from_utf8_lossy(&skip).contains("error=") {
            eprintln!("RawSub: {topic} refused: {}", String::from_utf8_lossy(&skip));
            return None;
        }
        let sub = RawSub { msgs: Arc::new(Mutex::new(vec![])), closed: Arc::new(Mutex::new(false)) };
        let (msgs, closed) = (sub.msgs.clone(), sub.closed.clone());
        std::thread::spawn(move || {
            loop {
                let mut len = [0u8; 4];
                if s.read_exact(&mut len).is_err() {
                    break;
                }
                let mut body = vec![0u8; u32::from_le_bytes(len) as usize];
                if s.read_exact(&mut body).is_err() {
                    break;
                }
                match T::decode(&body[..]) {
                    Ok(m) => msgs.lock().unwrap().push((Instant::now(), m)),
                    Err(e) => {
                        eprintln!("RawSub: cannot decode a {}: {e}", T::msg_type());
                        break;
                    }
                }
            }
            *closed.lock().unwrap() = true;
        });
        Some(sub)
    }

    pub fn last(&self) -> Option<T> {
        self.msgs.lock().unwrap().last().map(|(_, m)| m.clone())
    }

    pub fn find(&self, pred: impl Fn(&T) -> bool) -> Option<T> {
        self.msgs.lock().unwrap().iter().rev().find(|(_, m)| pred(m)).map(|(_, m)| m.clone())
    }

    pub fn is_closed(&self) -> bool {
        *self.closed.lock().unwrap()
    }
}

pub fn median(v: &mut [f64]) -> f64 {
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    if v.is_empty() {
        f64::NAN
    } else {
        v[v.len() / 2]
    }
}
