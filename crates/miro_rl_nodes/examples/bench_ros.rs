//! Pat-to-action latency of miro_bridge + engagement_learner on a live ROS graph (used by
//! scripts/bench-ros.sh; run it against nodes already started in namespace `--ns`).
//!
//! It keeps an episode under way by publishing `<ns>/person` at 5 Hz, then, `--pats` times:
//! publishes a head-pat bitmask (0x0010) on `<ns>/sensors/touch_head` (std_msgs/UInt16), holds it
//! `--hold-ms`, releases it (0) and waits `--gap-ms` (longer than the bridge's `~touch/debounce`).
//! Per pat it measures, from just before the pat is published (monotonic clock of this process):
//!
//! - **action**: until the next `<ns>/engagement/action` (EngagementAction, seq above the last)
//!   arrives here: bridge decodes the touch, learner rewards the step and chooses the next action.
//! - **bridge**: until the first `<ns>/motion_state` that carries that action's seq arrives: the
//!   bridge publishes it when it starts the new behaviour (at once, on receiving the action),
//!   right after the behaviour's first `control/cmd_vel` frame, so it marks the action's first
//!   command leaving the bridge.
//!
//! Usage: bench_ros [--ns /lat] [--pats 1000] [--hold-ms 20] [--gap-ms 40] [--person alice]

use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{mpsc, Arc};
use std::time::{Duration, Instant};

use miro_rl_nodes::msgs::{miro_rl_msgs, std_msgs};

/// Pat-to-action latency of miro_bridge + engagement_learner (see the file's docs).
#[derive(Debug, clap::Parser)]
#[command(name = "bench_ros")]
struct Opts {
    /// Namespace the nodes run in.
    #[arg(long, default_value = "/lat", value_parser = |s: &str| Ok::<_, String>(s.trim_end_matches('/').to_string()))]
    ns: String,
    /// Head pats to time.
    #[arg(long, default_value_t = 1000, value_parser = clap::value_parser!(u64).range(1..))]
    pats: u64,
    /// How long each pat holds the pad, ms.
    #[arg(long = "hold-ms", default_value = "20", value_parser = millis)]
    hold: Duration,
    /// Release time between pats, ms (must exceed the bridge's touch debounce).
    #[arg(long = "gap-ms", default_value = "40", value_parser = millis)]
    gap: Duration,
    /// The person id kept in view.
    #[arg(long, default_value = "alice")]
    person: String,
}

fn millis(s: &str) -> Result<Duration, String> {
    s.parse::<u64>().map(Duration::from_millis).map_err(|e| format!("{s:?}: {e}"))
}

/// The options; ROS remappings (`name:=value`) on the command line are left to rosrust.
fn opts() -> Opts {
    <Opts as clap::Parser>::parse_from(std::env::args().filter(|a| !a.contains(":=")))
}

enum Seen {
    Action(u64, Instant),
    Motion(u64, Instant),
}

/// An action event, or (a bridge report, recorded against its pat) nothing.
/// Pairs each pat with the bridge's first report of the action it caused. The report can come
/// before the action itself reaches this process (they travel on different connections).
#[derive(Default)]
struct Pairing {
    pat_of: HashMap<u64, Instant>,
    early: HashMap<u64, Instant>,
    bridge_ms: Vec<f64>,
}

impl Pairing {
    fn pat(&mut self, seq: u64, t0: Instant) {
        match self.early.remove(&seq) {
            Some(t) => self.bridge_ms.push((t - t0).as_secs_f64() * 1e3),
            None => {
                self.pat_of.insert(seq, t0);
            }
        }
    }

    /// An action event, returned; a motion report, paired or kept.
    fn take(&mut self, ev: Seen) -> Option<(u64, Instant)> {
        match ev {
            Seen::Action(seq, t) => Some((seq, t)),
            Seen::Motion(seq, t) => {
                match self.pat_of.remove(&seq) {
                    Some(t0) => self.bridge_ms.push((t - t0).as_secs_f64() * 1e3),
                    None => {
                        self.early.insert(seq, t);
                    }
                }
                None
            }
        }
    }
}

/// Nearest-rank percentile of sorted milliseconds.
fn pct(sorted: &[f64], p: f64) -> f64 {
    let rank = ((p / 100.0) * sorted.len() as f64).ceil().max(1.0) as usize;
    sorted[rank.min(sorted.len()) - 1]
}

fn report(name: &str, mut ms: Vec<f64>) {
    if ms.is_empty() {
        println!("{name}: n=0");
        return;
    }
    ms.sort_by(|a, b| a.total_cmp(b));
    let mean = ms.iter().sum::<f64>() / ms.len() as f64;
    println!(
        "{name}: n={} p50={:.3} p99={:.3} max={:.3} mean={:.3} ms",
        ms.len(),
        pct(&ms, 50.0),
        pct(&ms, 99.0),
        ms[ms.len() - 1],
        mean
    );
}

fn main() {
    let o = opts();
    if let Err(e) = rosrust::try_init("bench_ros") {
        eprintln!("bench_ros: cannot reach the ROS master: {e}");
        std::process::exit(1);
    }
    let (tx, rx) = mpsc::channel::<Seen>();
    let t = tx.clone();
    let _actions =
        rosrust::subscribe(&format!("{}/engagement/action", o.ns), 100, move |m: miro_rl_msgs::EngagementAction| {
            let _ = t.send(Seen::Action(m.seq, Instant::now()));
        })
        .expect("subscribe engagement/action");
    let last_motion = AtomicU64::new(u64::MAX);
    let _motion = rosrust::subscribe(&format!("{}/motion_state", o.ns), 100, move |m: miro_rl_msgs::MotionState| {
        let now = Instant::now();
        if last_motion.swap(m.action_seq, Ordering::SeqCst) != m.action_seq {
            let _ = tx.send(Seen::Motion(m.action_seq, now));
        }
    })
    .expect("subscribe motion_state");
    let head = rosrust::publish::<std_msgs::UInt16>(&format!("{}/sensors/touch_head", o.ns), 100).expect("advertise");
    let person = rosrust::publish::<miro_rl_msgs::Person>(&format!("{}/person", o.ns), 10).expect("advertise");
    let running = Arc::new(AtomicBool::new(true));
    let r = running.clone();
    let id = o.person.clone();
    let feeder = std::thread::spawn(move || {
        while r.load(Ordering::SeqCst) {
            let _ = person.send(miro_rl_msgs::Person { id: id.clone(), confidence: 0.9, ..Default::default() });
            std::thread::sleep(Duration::from_millis(200));
        }
    });

    // The episode is under way once the first action arrives.
    let start = Instant::now();
    let mut last_seq = loop {
        match rx.recv_timeout(Duration::from_secs(1)) {
            Ok(Seen::Action(seq, _)) => break seq,
            Ok(Seen::Motion(..)) => {}
            Err(_) if start.elapsed() > Duration::from_secs(30) => {
                eprintln!("bench_ros: no engagement action within 30 s: are the learner and bridge up in {}?", o.ns);
                std::process::exit(1);
            }
            Err(_) => {}
        }
    };
    if head.wait_for_subscribers(Some(Duration::from_secs(10))).is_err() || head.subscriber_count() == 0 {
        eprintln!("bench_ros: miro_bridge does not subscribe to {}/sensors/touch_head", o.ns);
        std::process::exit(1);
    }
    std::thread::sleep(Duration::from_millis(300));
    while rx.try_recv().is_ok() {}

    let mut action_ms = Vec::with_capacity(o.pats as usize);
    let mut pairing = Pairing::default();
    let mut lost = 0usize;
    let begun = Instant::now();
    for _ in 0..o.pats {
        let t0 = Instant::now();
        let _ = head.send(std_msgs::UInt16 { data: 0x0010 });
        let deadline = t0 + Duration::from_millis(500);
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            match rx.recv_timeout(left) {
                Ok(ev) => {
                    if let Some((seq, t)) = pairing.take(ev) {
                        if seq > last_seq {
                            last_seq = seq;
                            action_ms.push((t - t0).as_secs_f64() * 1e3);
                            pairing.pat(seq, t0);
                            break;
                        }
                    }
                }
                Err(_) => {
                    lost += 1;
                    break;
                }
            }
        }
        // Hold, release, wait out the debounce; keep taking bridge reports meanwhile.
        let mut pump = |until: Instant| {
            while let Ok(ev) = rx.recv_timeout(until.saturating_duration_since(Instant::now())) {
                let _ = pairing.take(ev);
            }
        };
        pump(t0 + o.hold);
        let _ = head.send(std_msgs::UInt16 { data: 0 });
        pump(Instant::now() + o.gap);
    }
    let end = Instant::now() + Duration::from_millis(200);
    while let Ok(ev) = rx.recv_timeout(end.saturating_duration_since(Instant::now())) {
        let _ = pairing.take(ev);
    }
    running.store(false, Ordering::SeqCst);
    let _ = feeder.join();
    println!(
        "pats={} lost={lost} bridge_unmatched={} duration={:.1}s hold={}ms gap={}ms",
        o.pats,
        pairing.pat_of.len(),
        begun.elapsed().as_secs_f64(),
        o.hold.as_millis(),
        o.gap.as_millis()
    );
    report("pat->engagement/action", action_ms);
    report("pat->bridge motion_state(action_seq)", pairing.bridge_ms);
}
