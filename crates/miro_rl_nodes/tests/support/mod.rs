//! Harness for the ROS integration tests: a ROS master of their own, the node binaries as child
//! processes, and a rosrust client in the test.
//!
//! rosrust can be initialised once per process, and each test wants a master of its own, so every
//! test runs its body in a child process: [`isolated`] re-runs this test binary with a filter that
//! selects just that test and an environment variable that says "you are the child", in a
//! process group of its own. The parent picks a free loopback port and a scratch folder. The child
//! starts `rosmaster --core -p PORT` (the master alone: roscore's roslaunch would put it in a
//! session of its own), inits rosrust against it, spawns the nodes, and stops them on drop
//! (including when an assertion panics). Everything the child starts stays in its process group,
//! so the parent ends whatever is left, on overrun or after the test, by killing that group.

#![allow(dead_code)] // not every test file uses every helper

use std::fmt::Display;
use std::fs::{self, File};
use std::net::{TcpListener, TcpStream};
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use miro_rl_nodes::msgs::std_srvs;

/// Set in the child: the name of the test it runs.
const CHILD: &str = "MIRO_RL_ROS_TEST";
const PORT: &str = "MIRO_RL_ROS_TEST_PORT";
const DIR: &str = "MIRO_RL_ROS_TEST_DIR";
/// What the child prints when the body returned (libtest exits 0 also when the filter matched nothing).
const PASSED: &str = "MIRO_RL_ROS_TEST_PASSED";

/// The `rosmaster` executable: `$MIRO_RL_ROSMASTER` when set, else /usr/bin first (Debian's
/// ROS), then PATH, then /opt/ros/*/bin.
pub fn rosmaster() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("MIRO_RL_ROSMASTER") {
        return Some(PathBuf::from(p)).filter(|p| p.is_file());
    }
    let mut dirs = vec![PathBuf::from("/usr/bin")];
    dirs.extend(std::env::split_paths(&std::env::var_os("PATH").unwrap_or_default()));
    if let Ok(entries) = fs::read_dir("/opt/ros") {
        dirs.extend(entries.filter_map(|e| e.ok()).map(|e| e.path().join("bin")));
    }
    dirs.into_iter().map(|d| d.join("rosmaster")).find(|p| p.is_file())
}

fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0").and_then(|l| l.local_addr()).expect("a free loopback port").port()
}

/// Runs `body` as test `test` in a child process with its own master (see the module docs).
/// `test` must be the name of the `#[test]` function calling this.
pub fn isolated(test: &str, timeout: Duration, body: impl FnOnce(&mut Graph)) {
    if std::env::var(CHILD).ok().as_deref() == Some(test) {
        let mut graph = Graph::start();
        body(&mut graph);
        graph.passed = true;
        drop(graph);
        println!("{PASSED} {test}");
        return;
    }
    let core = rosmaster().unwrap_or_else(|| {
        panic!(
            "rosmaster not found (looked at $MIRO_RL_ROSMASTER, or in /usr/bin, PATH and /opt/ros/*/bin): the ROS \
             integration tests need ROS 1. Install it (scripts/install-deps.sh) or source \
             /opt/ros/<distro>/setup.bash."
        )
    });
    let port = free_port();
    let stamp = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).unwrap().as_nanos();
    let dir = std::env::temp_dir().join(format!("miro_rl_{test}_{}_{stamp}", std::process::id()));
    fs::create_dir_all(&dir).unwrap();
    let log_path = dir.join("test.log");
    let log = File::create(&log_path).unwrap();
    let mut path = std::ffi::OsString::from("/usr/bin:");
    if let Some(bin) = core.parent().filter(|b| *b != Path::new("/usr/bin")) {
        path.push(bin.as_os_str());
        path.push(":");
    }
    path.push(std::env::var_os("PATH").unwrap_or_default());
    let mut child = Command::new(std::env::current_exe().unwrap())
        .args([test, "--exact", "--nocapture", "--test-threads=1"])
        .env(CHILD, test)
        .env(PORT, port.to_string())
        .env(DIR, &dir)
        .env("ROS_MASTER_URI", format!("http://localhost:{port}"))
        .env("ROS_HOSTNAME", "localhost")
        .env_remove("ROS_IP")
        .env_remove("ROS_NAMESPACE")
        .env("ROS_HOME", dir.join("ros_home"))
        .env("ROS_LOG_DIR", dir.join("ros_log"))
        .env("PYENV_VERSION", "system")
        .env("PATH", path)
        .env("RUST_BACKTRACE", "1")
        .current_dir(&dir)
        .stdin(Stdio::null())
        .stdout(log.try_clone().unwrap())
        .stderr(log)
        .process_group(0)
        .spawn()
        .expect("cannot re-run the test binary");
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break Some(s);
        }
        if start.elapsed() > timeout {
            break None;
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    // The child's group: the child itself on overrun, and anything it left running either way.
    kill_group(child.id());
    let _ = child.wait();
    let out = fs::read_to_string(&log_path).unwrap_or_default();
    let ran = out.contains(&format!("{PASSED} {test}"));
    match status {
        Some(s) if s.success() && ran => {
            println!("{out}");
            let _ = fs::remove_dir_all(&dir);
        }
        Some(s) => panic!(
            "{test} failed in its child process ({s}); its output, and the node logs in {}:\n{out}",
            dir.display()
        ),
        None => panic!(
            "{test} did not finish within {timeout:?} (its processes were killed); output so far, node logs in {}:\n{out}",
            dir.display()
        ),
    }
}

/// Sends `sig` (e.g. "INT", "KILL") to `pid`.
pub fn signal(pid: u32, sig: &str) {
    let _ =
        Command::new("kill").args(["-s", sig, &pid.to_string()]).stdout(Stdio::null()).stderr(Stdio::null()).status();
}

/// SIGKILLs every process in process group `pgid`.
pub fn kill_group(pgid: u32) {
    signal_group(pgid, "KILL");
}

fn signal_group(pgid: u32, sig: &str) {
    let group = format!("-{pgid}");
    let _ = Command::new("kill").args(["-s", sig, "--", &group]).stdout(Stdio::null()).stderr(Stdio::null()).status();
}

/// Polls `f` every 20 ms until it returns `Some`; panics naming `what` after `timeout`.
pub fn wait_until<T>(timeout: Duration, what: impl Display, mut f: impl FnMut() -> Option<T>) -> T {
    let start = Instant::now();
    loop {
        if let Some(v) = f() {
            return v;
        }
        if start.elapsed() > timeout {
            panic!("timed out after {timeout:?} waiting for {what}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// A child process with its output in a log file; stopped (SIGINT, then SIGKILL) on drop.
pub struct Proc {
    pub name: String,
    child: Child,
    log: PathBuf,
    status: Option<ExitStatus>,
}

impl Proc {
    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    pub fn log(&self) -> String {
        fs::read_to_string(&self.log).unwrap_or_default()
    }

    pub fn log_path(&self) -> &Path {
        &self.log
    }

    /// The exit status, if it has exited.
    pub fn exited(&mut self) -> Option<ExitStatus> {
        if self.status.is_none() {
            self.status = self.child.try_wait().unwrap();
        }
        self.status
    }

    pub fn wait_exit(&mut self, timeout: Duration) -> Option<ExitStatus> {
        let start = Instant::now();
        while start.elapsed() < timeout {
            if let Some(s) = self.exited() {
                return Some(s);
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        None
    }

    /// SIGINT, as roslaunch and Ctrl-C send it; returns the exit status (panics after `timeout`).
    pub fn interrupt(&mut self, timeout: Duration) -> ExitStatus {
        signal(self.pid(), "INT");
        match self.wait_exit(timeout) {
            Some(s) => s,
            None => panic!("{} did not exit within {timeout:?} of SIGINT; its log:\n{}", self.name, self.log()),
        }
    }

    /// SIGKILL (kill -9) and reap.
    pub fn kill9(&mut self) -> ExitStatus {
        let _ = self.child.kill();
        let s = self.child.wait().unwrap();
        self.status = Some(s);
        s
    }
}

impl Drop for Proc {
    fn drop(&mut self) {
        if self.exited().is_some() {
            return;
        }
        signal(self.pid(), "INT");
        if self.wait_exit(Duration::from_secs(5)).is_none() {
            self.kill9();
        }
    }
}

/// The test's ROS graph: its master, its scratch folder, and the nodes it starts.
pub struct Graph {
    pub dir: PathBuf,
    pub port: u16,
    spawned: usize,
    passed: bool,
    master: Option<Proc>,
}

impl Graph {
    fn start() -> Graph {
        let port: u16 = std::env::var(PORT).unwrap().parse().unwrap();
        let dir = PathBuf::from(std::env::var(DIR).unwrap());
        let log = dir.join("rosmaster.log");
        let out = File::create(&log).unwrap();
        let core = rosmaster().expect("rosmaster");
        let child = Command::new(&core)
            .args(["--core", "-p", &port.to_string()])
            .current_dir(&dir)
            .stdin(Stdio::null())
            .stdout(out.try_clone().unwrap())
            .stderr(out)
            .spawn()
            .unwrap_or_else(|e| panic!("cannot start {}: {e}", core.display()));
        let mut graph = Graph {
            dir,
            port,
            spawned: 0,
            passed: false,
            master: Some(Proc { name: "rosmaster".into(), child, log, status: None }),
        };
        let start = Instant::now();
        loop {
            let core = graph.master.as_mut().unwrap();
            if let Some(s) = core.exited() {
                panic!("rosmaster -p {port} exited ({s}) before the master answered:\n{}", core.log());
            }
            if start.elapsed() > Duration::from_secs(40) {
                panic!("the master on port {port} did not answer within 40 s:\n{}", core.log());
            }
            if TcpStream::connect(("127.0.0.1", port)).is_ok()
                && rosrust::try_init_with_options("ros_nodes_test", false).is_ok()
            {
                break;
            }
            std::thread::sleep(Duration::from_millis(100));
        }
        println!("master up on port {port} after {:.1} s", start.elapsed().as_secs_f64());
        graph
    }

    /// Starts node binary `bin` as `__name:=name` with extra command-line `args`
    /// (`_param:=value`, `topic:=other`, `__ns:=/ns`).
    pub fn node(&mut self, bin: &str, name: &str, args: &[String]) -> Proc {
        self.spawned += 1;
        let log = self.dir.join(format!("{name}.{}.log", self.spawned));
        let out = File::create(&log).unwrap();
        let child = Command::new(bin)
            .arg(format!("__name:={name}"))
            .args(args)
            .current_dir(&self.dir)
            .stdin(Stdio::null())
            .stdout(out.try_clone().unwrap())
            .stderr(out)
            .spawn()
            .unwrap_or_else(|e| panic!("cannot start {bin}: {e}"));
        Proc { name: name.into(), child, log, status: None }
    }
}

impl Drop for Graph {
    fn drop(&mut self) {
        if !self.passed {
            eprintln!("scratch folder (node logs, tables) kept: {}", self.dir.display());
        }
        drop(self.master.take());
    }
}

/// Every message received on a topic, in order.
pub struct Inbox<T>(Arc<Mutex<Vec<T>>>);

impl<T> Clone for Inbox<T> {
    fn clone(&self) -> Self {
        Inbox(self.0.clone())
    }
}

impl<T: rosrust::Message> Inbox<T> {
    /// Subscribes to `topic`. The subscriber is never dropped (rosrust #218: dropping one can
    /// hang); it lives until the test process exits.
    pub fn subscribe(topic: &str) -> Inbox<T> {
        let inbox = Inbox(Arc::new(Mutex::new(vec![])));
        let i = inbox.clone();
        let sub = rosrust::subscribe(topic, 1000, move |m: T| i.0.lock().unwrap().push(m))
            .unwrap_or_else(|e| panic!("cannot subscribe to {topic}: {e}"));
        std::mem::forget(sub);
        inbox
    }

    pub fn all(&self) -> Vec<T> {
        self.0.lock().unwrap().clone()
    }

    pub fn len(&self) -> usize {
        self.0.lock().unwrap().len()
    }

    pub fn last(&self) -> Option<T> {
        self.0.lock().unwrap().last().cloned()
    }

    pub fn clear(&self) {
        self.0.lock().unwrap().clear()
    }

    /// The latest message so far that satisfies `pred`, waiting up to `timeout` for one.
    pub fn wait(&self, timeout: Duration, what: impl Display, mut pred: impl FnMut(&T) -> bool) -> T {
        wait_until(timeout, what, || self.0.lock().unwrap().iter().rev().find(|m| pred(m)).cloned())
    }
}

/// A publisher with a large queue.
pub fn publisher<T: rosrust::Message>(topic: &str) -> rosrust::Publisher<T> {
    rosrust::publish(topic, 1000).unwrap_or_else(|e| panic!("cannot advertise {topic}: {e}"))
}

/// Calls a `std_srvs/Trigger` service (waiting up to 15 s for it to appear).
pub fn trigger(service: &str) -> std_srvs::TriggerRes {
    rosrust::wait_for_service(service, Some(Duration::from_secs(15)))
        .unwrap_or_else(|e| panic!("service {service} did not appear: {e}"));
    let client = rosrust::client::<std_srvs::Trigger>(service).unwrap();
    client
        .req(&std_srvs::TriggerReq {})
        .unwrap_or_else(|e| panic!("calling {service}: {e}"))
        .unwrap_or_else(|e| panic!("{service} answered with an error: {e}"))
}

/// Publishes `make(i)` every `period` on a thread of its own while not paused.
pub struct Feeder {
    paused: Arc<AtomicBool>,
    quit: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl Feeder {
    pub fn start<T: rosrust::Message>(
        publisher: &rosrust::Publisher<T>,
        period: Duration,
        mut make: impl FnMut(u64) -> T + Send + 'static,
    ) -> Feeder {
        let paused = Arc::new(AtomicBool::new(false));
        let quit = Arc::new(AtomicBool::new(false));
        let (p, q, publisher) = (paused.clone(), quit.clone(), publisher.clone());
        let thread = std::thread::spawn(move || {
            let mut i = 0;
            while !q.load(Ordering::SeqCst) {
                if !p.load(Ordering::SeqCst) {
                    let _ = publisher.send(make(i));
                    i += 1;
                }
                std::thread::sleep(period);
            }
        });
        Feeder { paused, quit, thread: Some(thread) }
    }

    pub fn pause(&self) {
        self.paused.store(true, Ordering::SeqCst);
        std::thread::sleep(Duration::from_millis(50)); // let a send under way finish
    }

    pub fn resume(&self) {
        self.paused.store(false, Ordering::SeqCst);
    }
}

impl Drop for Feeder {
    fn drop(&mut self) {
        self.quit.store(true, Ordering::SeqCst);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// Bytes of a file, or a panic naming it.
pub fn read(path: &Path) -> Vec<u8> {
    fs::read(path).unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()))
}
