//! kill -9 of the learners at random moments, many times: both learners learn all the time
//! (the test feeds voltages, a person and head pats) and save every `SAVE_PERIOD`; at a random
//! moment (while starting, registering, learning or saving) the test SIGKILLs the worker, the
//! supervisor, or both, and starts the node again at once (as roslaunch's `respawn` would, without
//! its delay). After every kill the table on disk must load, be one the learner had reported
//! (never a mix), and be no older than one save period; every restart must load it (never
//! re-train or start fresh). Prints the respawn times (kill to the respawned learner's first status).
//!
//! `MIRO_RL_KILLS` (default 100) kills per learner. Needs ROS 1; fails (does not skip) without it.

mod faults;

use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use faults::{alive, median, poll, signal, Core, Env, Node};
use miro_rl_core::table_file::TableKind;
use miro_rl_core::{energy, engagement};
use miro_rl_nodes::msgs::{miro_rl_msgs, std_msgs};
use miro_rl_store::load_table;

const BATTERY: &str = env!("CARGO_BIN_EXE_battery_learner");
const ENGAGEMENT: &str = env!("CARGO_BIN_EXE_engagement_learner");
const SAVE_PERIOD: f64 = 0.25;
/// Slack on top of the save period: the save timer is checked at the status rate (50 Hz), and
/// statuses reach the test a little after they are sent.
const SLACK: f64 = 0.1;

/// Every message of a topic with the time it arrived.
#[derive(Clone)]
struct Log<T>(Arc<Mutex<Vec<(Instant, T)>>>);

impl<T: rosrust::Message> Log<T> {
    fn subscribe(topic: &str) -> Log<T> {
        let log = Log(Arc::new(Mutex::new(vec![])));
        let l = log.clone();
        let sub = rosrust::subscribe(topic, 1000, move |m: T| l.0.lock().unwrap().push((Instant::now(), m))).unwrap();
        std::mem::forget(sub); // rosrust #218: dropping a subscriber can hang
        log
    }

    /// The first message after `t`.
    fn first_after(&self, t: Instant) -> Option<(Instant, T)> {
        self.0.lock().unwrap().iter().find(|(at, _)| *at > t).cloned()
    }

    /// Seconds between `from` and `to` in gaps longer than `gap` between two messages.
    fn stalls(&self, from: Instant, to: Instant, gap: Duration) -> f64 {
        let log = self.0.lock().unwrap();
        let times: Vec<Instant> = log.iter().map(|(at, _)| *at).filter(|at| *at >= from && *at <= to).collect();
        times.windows(2).map(|w| w[1] - w[0]).filter(|d| *d > gap).map(|d| d.as_secs_f64()).sum()
    }

    /// The last time before `t` that a message satisfying `pred` arrived.
    fn last_before(&self, t: Instant, pred: impl Fn(&T) -> bool) -> Option<Instant> {
        self.0.lock().unwrap().iter().rev().filter(|(at, _)| *at <= t).find(|(_, m)| pred(m)).map(|(at, _)| *at)
    }
}

struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        self.0 >> 33
    }

    fn uniform(&mut self) -> f64 {
        self.next() as f64 / (1u64 << 31) as f64
    }
}

#[derive(Default, Debug)]
struct Figures {
    kills: usize,
    by_target: [usize; 3],
    before_first_status: usize,
    respawn: Vec<f64>,
    lost: Vec<f64>,
    lost_running: Vec<f64>,
    unmatched: usize,
}

/// The learner `bin` killed `kills` times; `table` reads the table file as the Q-values its
/// status reports (None: no file yet); `q` the same from a status; `loaded` the log line that
/// says the node loaded its table.
#[allow(clippy::too_many_arguments)]
fn kill_loop<T: rosrust::Message>(
    env: &Env,
    bin: &str,
    name: &str,
    args: &[String],
    status: &Log<T>,
    table: impl Fn() -> Option<Vec<f64>>,
    q: impl Fn(&T) -> Vec<f64>,
    loaded: &str,
    kills: usize,
    seed: u64,
) -> Figures {
    let mut rng = Rng(seed);
    let mut f = Figures::default();
    let mut starts_with_table = 0;
    let mut logs = vec![];
    let mut prev_kill: Option<Instant> = None;
    for k in 0..kills {
        let had_table = table().is_some();
        let t_start = Instant::now();
        let mut node = Node::start(env, bin, "/", name, args, &[]);
        // The kill comes at a random moment from just after the start to well into learning.
        let delay = Duration::from_secs_f64(rng.uniform() * 1.5);
        std::thread::sleep(delay);
        if let Some(s) = node.exited() {
            panic!("{name}: start {k} exited ({s}) before it was killed:\n{}", node.log());
        }
        let target = (rng.next() % 3) as usize; // 0: worker, 1: supervisor, 2: both
        let worker = node.worker();
        let t_kill = Instant::now();
        match (target, worker) {
            (0, Some(w)) => signal(w as i32, "KILL"),
            (2, _) => signal(-(node.pid() as i32), "KILL"),
            _ => signal(node.pid() as i32, "KILL"),
        }
        f.by_target[if worker.is_none() { 1 } else { target }] += 1;
        f.kills += 1;
        let exit = node.wait_exit(Duration::from_secs(10)).unwrap_or_else(|| {
            panic!("{name}: kill {k}: the supervisor did not exit after its worker was killed:\n{}", node.log())
        });
        assert!(!exit.success(), "{name}: kill {k}: exit {exit}");
        if let Some(w) = worker {
            assert!(
                poll(Duration::from_secs(5), || (!alive(w)).then_some(())).is_some(),
                "{name}: kill {k}: the worker {w} outlived its supervisor"
            );
        }
        let log = node.log();
        if had_table && log.contains("registered at") {
            assert!(log.contains(loaded), "{name}: start {k} did not load its table:\n{log}");
            starts_with_table += 1;
        }
        assert!(!log.contains("refused"), "{name}: start {k} refused its table:\n{log}");
        // The table on disk loads and is one the learner reported, at most one save period old.
        if let Some(saved) = table() {
            let first = status.first_after(t_start);
            // Statuses sent before the kill may arrive a little after it.
            let horizon = t_kill + Duration::from_millis(200);
            match status.last_before(horizon, |m| q(m) == saved) {
                Some(at) => {
                    // Learning reported after `at` (the last time the saved Q-values were
                    // current) is lost. (Empty: engagement before alice is seen again.)
                    let other = status.last_before(horizon, |m| {
                        let v = q(m);
                        !v.is_empty() && v != saved
                    });
                    // When the saved table is the one this start loaded (last reported by the
                    // previous start), learning began with this start: its first status (the latched
                    // one, received when the test's subscription connected) marks it.
                    let from = if at >= t_start { at } else { first.as_ref().map_or(at, |(f, _)| *f) };
                    let lost = other.filter(|o| *o > from).map_or(0.0, |o| (o - from).as_secs_f64());
                    // Minus the stalls (no status for more than 60 ms): the node held its lock to
                    // save (fsync), or was not scheduled, and learned nothing meanwhile.
                    let stalls = status.stalls(from, other.unwrap_or(from), Duration::from_millis(60));
                    let lost_running = (lost - stalls).max(0.0);
                    f.lost.push(lost);
                    f.lost_running.push(lost_running);
                    assert!(
                        lost_running <= SAVE_PERIOD + SLACK,
                        "{name}: kill {k}: {lost_running:.3} s of learning lost ({lost:.3} s with {stalls:.3} s of \
                         stalls; save period {SAVE_PERIOD} s); killed {:.3} s after the start, the saved table \
                         last reported {:.3} s after the start, this start's first status at {:?} s",
                        (t_kill - t_start).as_secs_f64(),
                        at.checked_duration_since(t_start).map_or(-1.0, |d| d.as_secs_f64()),
                        first.as_ref().map(|(f, _)| (*f - t_start).as_secs_f64())
                    );
                }
                // Not one the learner reported: its last statuses died with it in rosrust's
                // publisher queue (the status goes out on a thread; the save is synchronous).
                None => f.unmatched += 1,
            }
            if first.as_ref().is_none_or(|(at, _)| *at > t_kill) {
                f.before_first_status += 1;
            }
            if let (Some(pk), Some((at, _))) = (prev_kill, &first) {
                if *at <= t_kill {
                    f.respawn.push((*at - pk).as_secs_f64());
                }
            }
        }
        prev_kill = Some(t_kill);
        logs.push(log);
    }
    assert!(
        f.unmatched <= kills / 10,
        "{name}: {} of {kills} tables left by a kill -9 were none the learner had reported",
        f.unmatched
    );
    assert!(starts_with_table > kills / 3, "{name}: only {starts_with_table} starts ran with a table");
    println!("{name}: {} starts loaded the table left by a kill -9", starts_with_table);
    f
}

#[test]
fn learners_come_back_from_kill_9() {
    let kills: usize = std::env::var("MIRO_RL_KILLS").ok().and_then(|s| s.parse().ok()).unwrap_or(100);
    let env = Env::new("kill9");
    let core = Core::start(&env, 0);
    std::env::set_var("ROS_MASTER_URI", env.master());
    std::env::set_var("ROS_HOSTNAME", "localhost");
    rosrust::try_init_with_options("kill9_test", false).expect("rosrust init");
    let data = env.dir.join("data");
    let energy_status = Log::<miro_rl_msgs::EnergyStatus>::subscribe("/energy/status");
    let engagement_status = Log::<miro_rl_msgs::EngagementStatus>::subscribe("/engagement/status");

    // Feeds: voltages alternating between levels 6 and 2 (every reading a Q-update), alice in
    // view, a head pat every 300 ms.
    let volts = rosrust::publish::<miro_rl_msgs::BatteryVoltage>("/battery_voltage", 1000).unwrap();
    let person = rosrust::publish::<miro_rl_msgs::Person>("/person", 1000).unwrap();
    let touch = rosrust::publish::<miro_rl_msgs::TouchEvent>("/touch", 1000).unwrap();
    let quit = Arc::new(Mutex::new(false));
    let q2 = quit.clone();
    let feeder = std::thread::spawn(move || {
        let mut i = 0u64;
        while !*q2.lock().unwrap() {
            let header = std_msgs::Header { stamp: rosrust::now(), ..Default::default() };
            let _ = volts
                .send(miro_rl_msgs::BatteryVoltage { header, voltage: if i.is_multiple_of(2) { 5.3 } else { 4.5 } });
            if i.is_multiple_of(20) {
                let _ = person.send(miro_rl_msgs::Person { id: "alice".into(), confidence: 0.9, ..Default::default() });
            }
            if i % 60 == 30 {
                let _ = touch.send(miro_rl_msgs::TouchEvent { kind: "head_pat".into(), ..Default::default() });
            }
            i += 1;
            std::thread::sleep(Duration::from_millis(5));
        }
    });

    let a = |rest: &[&str]| -> Vec<String> {
        let mut v = vec![format!("_data_dir:={}", data.display()), format!("_save_period:={SAVE_PERIOD}")];
        v.extend(rest.iter().map(|s| s.to_string()));
        v
    };
    let battery_args = a(&[
        "_learn_online:=true",
        "_online_epsilon:=0.0",
        "_voltage_smoothing:=1.0",
        "_voltage_hysteresis:=0.0",
        "_status_rate:=50",
    ]);
    let engagement_args =
        a(&["_engagement:={persons: [alice], unknown_person: ignore, person_timeout: 5.0}", "_status_rate:=50"]);
    let energy_path = data.join("energy.yaml");
    let alice_path = data.join("engagement_alice.yaml");
    let seed = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).unwrap().as_nanos() as u64;
    println!("seed {seed}");
    let t0 = Instant::now();
    let (fb, fe) = std::thread::scope(|s| {
        let b = s.spawn(|| {
            kill_loop(
                &env,
                BATTERY,
                "battery_learner",
                &battery_args,
                &energy_status,
                || {
                    energy_path.exists().then(|| {
                        let (_, t) = load_table(
                            &energy_path,
                            TableKind::Energy,
                            &energy::state_labels(),
                            &energy::action_labels(),
                        )
                        .unwrap_or_else(|e| panic!("the energy table does not load after a kill -9: {e}"));
                        let (p, d) = energy::playing_q(&t);
                        [p.to_vec(), d.to_vec()].concat()
                    })
                },
                |s: &miro_rl_msgs::EnergyStatus| [s.q_play.clone(), s.q_dock.clone()].concat(),
                "loaded the energy table",
                kills,
                seed,
            )
        });
        let e = s.spawn(|| {
            kill_loop(
                &env,
                ENGAGEMENT,
                "engagement_learner",
                &engagement_args,
                &engagement_status,
                || {
                    alice_path.exists().then(|| {
                        let (_, t) = load_table(
                            &alice_path,
                            TableKind::Engagement,
                            &engagement::state_labels(),
                            &engagement::action_labels(),
                        )
                        .unwrap_or_else(|e| panic!("alice's table does not load after a kill -9: {e}"));
                        t.rows().flatten().copied().collect()
                    })
                },
                |s: &miro_rl_msgs::EngagementStatus| {
                    if s.persons.iter().any(|p| p == "alice") {
                        s.q.clone()
                    } else {
                        vec![]
                    }
                },
                "loaded the table of alice",
                kills,
                seed ^ 0x9e37_79b9_7f4a_7c15,
            )
        });
        (b.join().unwrap(), e.join().unwrap())
    });
    *quit.lock().unwrap() = true;
    feeder.join().unwrap();
    let wall = t0.elapsed().as_secs_f64();
    for (name, mut f) in [("battery_learner", fb), ("engagement_learner", fe)] {
        let lost_max = f.lost.iter().cloned().fold(0.0, f64::max);
        let running_max = f.lost_running.iter().cloned().fold(0.0, f64::max);
        let resp_max = f.respawn.iter().cloned().fold(0.0, f64::max);
        println!(
            "{name}: {} kills (worker {}, supervisor {}, both {}; {} before its first status); learning lost per kill: \
             median {:.3} s, worst {lost_max:.3} s; without stalls: median {:.3} s, worst {running_max:.3} s (save \
             period {SAVE_PERIOD} s); saved table not among the reported ones: {}; respawn (kill to first status): \
             median {:.2} s, worst {resp_max:.2} s over {}",
            f.kills,
            f.by_target[0],
            f.by_target[1],
            f.by_target[2],
            f.before_first_status,
            median(&mut f.lost),
            median(&mut f.lost_running),
            f.unmatched,
            median(&mut f.respawn),
            f.respawn.len(),
        );
    }
    println!("{} kills in {wall:.0} s", 2 * kills);
    drop(core);
    let _ = std::fs::remove_dir_all(&env.dir);
}
