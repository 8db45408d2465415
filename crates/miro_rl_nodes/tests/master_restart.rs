//! The suite survives restarts of the ROS master: the mock robot, the bridge and both learners
//! run (supervised, as every node binary does by default) against a roscore the test owns; the
//! test kills the roscore (kill -9 of roscore, rosmaster and rosout), starts a new one on the
//! same port, and measures the time from the new master answering until every node is
//! registered again with all its publishers, subscribers and services, its private params are
//! back as the launch had set them, and data flows end to end again (the mock's battery reaches
//! the battery learner through the bridge: the learner's fresh status carries a voltage).
//! It also checks that no learning is lost: the table on disk after each restart is the one the
//! old learner last reported.
//!
//! In the first rounds the master stays away for a while (`OUTAGE`): the bridge, still connected
//! to the robot peer to peer, must stop the wheels within its `master_timeout` (1.5 s) and
//! keep them stopped until the master is back.
//!
//! `MIRO_RL_MASTER_RESTARTS` (default 20) sets the number of restarts. Needs ROS 1; fails (does
//! not skip) without it.

mod faults;

use std::collections::BTreeMap;
use std::path::Path;
use std::time::{Duration, Instant};

use faults::{median, merge, poll, st, yaml_value, Core, Env, Node, RawSub};
use miro_rl_core::energy;
use miro_rl_core::table_file::TableKind;
use miro_rl_nodes::msgs::geometry_msgs::TwistStamped;
use miro_rl_nodes::msgs::miro_rl_msgs::{BehaviourStatus, EnergyStatus};
use miro_rl_nodes::supervise::xmlrpc::Value;

const MOCK: &str = env!("CARGO_BIN_EXE_mock_miro");
const BRIDGE: &str = env!("CARGO_BIN_EXE_miro_bridge");
const BATTERY: &str = env!("CARGO_BIN_EXE_battery_learner");
const ENGAGEMENT: &str = env!("CARGO_BIN_EXE_engagement_learner");
const NS: &str = "/miro";
/// The promise: recovered within this long of a new master appearing.
const BOUND: Duration = Duration::from_secs(10);
/// Rounds with a long outage, and its length.
const OUTAGE_ROUNDS: usize = 3;
const OUTAGE: Duration = Duration::from_secs(4);
/// The bridge's `master_timeout` (config default) plus one poll period and a margin for load.
const WHEELS_STOP_WITHIN: Duration = Duration::from_millis(2500);
const CMD_VEL: &str = "/miro/control/cmd_vel";
const BEHAVIOUR: &str = "/miro/behaviour/status";

fn config(file: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config").join(file)
}

/// What roslaunch would put on the master for mock.launch (configs loaded into each node's
/// private namespace, plus the launch file's own params).
fn launch_params(data: &Path) -> Vec<(String, Value)> {
    let data = Value::String(data.display().to_string());
    let robot = Value::from("miro");
    vec![
        (
            format!("{NS}/mock_miro"),
            merge(
                merge(yaml_value(&config("mock.yaml")), yaml_value(&config("dock.yaml"))),
                st(vec![
                    ("robot", robot.clone()),
                    ("battery", st(vec![("time_scale", Value::Double(200.0))])),
                    ("personas", Value::Array(vec![Value::String(config("persona_alice.yaml").display().to_string())])),
                ]),
            ),
        ),
        (
            format!("{NS}/miro_bridge"),
            merge(
                merge(yaml_value(&config("bridge.yaml")), yaml_value(&config("dock.yaml"))),
                st(vec![("robot", robot.clone())]),
            ),
        ),
        (
            format!("{NS}/battery_learner"),
            merge(
                yaml_value(&config("energy.yaml")),
                st(vec![
                    ("robot", robot.clone()),
                    ("config_file", Value::String(config("energy.yaml").display().to_string())),
                    ("data_dir", data.clone()),
                    ("learn_online", Value::Bool(true)),
                    ("save_period", Value::Double(2.0)),
                    ("status_rate", Value::Double(20.0)),
                ]),
            ),
        ),
        (
            format!("{NS}/engagement_learner"),
            merge(
                yaml_value(&config("engagement.yaml")),
                st(vec![
                    ("robot", robot),
                    ("config_file", Value::String(config("engagement.yaml").display().to_string())),
                    ("data_dir", data),
                    ("save_period", Value::Double(2.0)),
                ]),
            ),
        ),
    ]
}

fn energy_table_q(path: &Path) -> (Vec<f64>, Vec<f64>) {
    let (_, table) =
        miro_rl_store::load_table(path, TableKind::Energy, &energy::state_labels(), &energy::action_labels())
            .unwrap_or_else(|e| panic!("the energy table does not load: {e}"));
    let (p, d) = energy::playing_q(&table);
    (p.to_vec(), d.to_vec())
}

const STATUS: &str = "/miro/energy/status";

/// A fresh subscription to the battery learner's status on the current master.
fn subscribe_status(env: &Env, n: usize) -> Option<RawSub<EnergyStatus>> {
    let uri = env.publishers(STATUS).into_iter().next()?;
    RawSub::connect(&uri, STATUS, &format!("/fault_test_{n}"))
}

#[test]
fn suite_recovers_from_master_restarts() {
    let restarts: usize = std::env::var("MIRO_RL_MASTER_RESTARTS").ok().and_then(|s| s.parse().ok()).unwrap_or(20);
    let env = Env::new("master_restart");
    let data = env.dir.join("data");
    let mut core = Some(Core::start(&env, 0));
    let params = launch_params(&data);
    for (k, v) in &params {
        env.set_param(k, v.clone());
    }
    let names = ["mock_miro", "miro_bridge", "battery_learner", "engagement_learner"];
    let mut nodes: Vec<Node> = [MOCK, BRIDGE, BATTERY, ENGAGEMENT]
        .iter()
        .zip(names)
        .map(|(bin, name)| Node::start(&env, bin, NS, name, &[], &[]))
        .collect();
    let full = |n: &str| format!("{NS}/{n}");

    // The graph as it settles after the first start: what every recovery must reach again.
    let ready = |env: &Env| -> Option<BTreeMap<String, usize>> {
        let g = env.graph()?;
        let mut sizes = BTreeMap::new();
        for n in names {
            sizes.insert(n.to_string(), g.get(&full(n))?.len());
        }
        Some(sizes)
    };
    poll(Duration::from_secs(60), || ready(&env)).unwrap_or_else(|| {
        panic!("the suite did not come up within 60 s; logs in {}", env.dir.display());
    });
    let sub = poll(Duration::from_secs(30), || subscribe_status(&env, 0)).expect("subscribe to the energy status");
    poll(Duration::from_secs(30), || sub.find(|s| s.voltage.is_finite())).expect("a status with a voltage");
    std::thread::sleep(Duration::from_secs(2));
    let g0 = env.graph().unwrap();
    let baseline: BTreeMap<String, _> = names.iter().map(|n| (n.to_string(), g0[&full(n)].clone())).collect();
    for (n, set) in &baseline {
        println!("{n}: {} publishers, subscribers and services", set.len());
    }
    let param0: BTreeMap<String, Value> =
        names.iter().map(|n| (n.to_string(), env.get_param(&full(n)).expect("private params"))).collect();
    let mut sub = sub;

    let mut recovery = vec![];
    let mut since_kill = vec![];
    let mut worst_part = String::new();
    let table = data.join("energy.yaml");
    let mut checked_tables = 0;
    let mut moving_before = 0;
    for round in 1..=restarts {
        let old_pid = core.as_ref().unwrap().pid;
        let wheels = if round <= OUTAGE_ROUNDS {
            let uri = env.publishers(CMD_VEL).into_iter().next().expect("the bridge publishes cmd_vel");
            let w = RawSub::<TwistStamped>::connect(&uri, CMD_VEL, &format!("/wheels_{round}")).expect("cmd_vel");
            let uri = env.publishers(BEHAVIOUR).into_iter().next().expect("the bridge publishes behaviour/status");
            let b = RawSub::<BehaviourStatus>::connect(&uri, BEHAVIOUR, &format!("/safety_{round}")).expect("status");
            std::thread::sleep(Duration::from_secs(2));
            Some((w, b))
        } else {
            None
        };
        let t_kill = Instant::now();
        core.take().unwrap().kill();
        if let Some((w, b)) = wheels {
            std::thread::sleep(OUTAGE);
            let status = b.msgs.lock().unwrap();
            let said =
                status.iter().filter(|(t, _)| *t >= t_kill).map(|(_, s)| (s.safety_event.clone(), s.stale.clone()));
            let said: Vec<_> = said.collect();
            println!("restart {round}: behaviour/status while the master was away: {said:?}");
            assert!(
                said.iter().any(|(e, stale)| e == "master_lost" && stale == &["master"]),
                "restart {round}: the bridge never said the master was lost (and only that)"
            );
            let msgs = w.msgs.lock().unwrap();
            let moving = |m: &TwistStamped| m.twist.linear.x != 0.0 || m.twist.angular.z != 0.0;
            let after: Vec<_> = msgs.iter().filter(|(t, _)| *t >= t_kill + WHEELS_STOP_WITHIN).collect();
            let moved = msgs.iter().filter(|(t, m)| *t < t_kill && moving(m)).count();
            moving_before += moved;
            let stopped_at = msgs.iter().rposition(|(_, m)| moving(m)).map(|i| msgs[i].0.duration_since(t_kill));
            println!(
                "restart {round}: master away {OUTAGE:?}: {} cmd_vel frames after {WHEELS_STOP_WITHIN:?}, \
                 {moved} moving frames before the kill, last moving frame {stopped_at:?} after the kill",
                after.len()
            );
            assert!(after.len() > 10, "restart {round}: the bridge stopped sending cmd_vel without a master");
            assert!(
                after.iter().all(|(_, m)| !moving(m)),
                "restart {round}: the wheels still turn {WHEELS_STOP_WITHIN:?} after the master went away"
            );
        }
        let new = Core::start(&env, round);
        assert_ne!(new.pid, old_pid);
        let t_up = Instant::now();
        core = Some(new);
        // Registered with everything, params back, data flowing.
        let mut parts: BTreeMap<&str, f64> = BTreeMap::new();
        let mut fresh: Option<RawSub<EnergyStatus>> = None;
        let done = poll(BOUND + Duration::from_secs(20), || {
            let now = t_up.elapsed().as_secs_f64();
            if !parts.contains_key("registered") {
                let g = env.graph()?;
                let all = baseline.iter().all(|(n, want)| g.get(&full(n)).is_some_and(|have| want.is_subset(have)));
                if !all {
                    return None;
                }
                parts.insert("registered", now);
            }
            if !parts.contains_key("params") {
                if !param0.iter().all(|(n, v)| env.get_param(&full(n)).as_ref() == Some(v)) {
                    return None;
                }
                parts.insert("params", now);
            }
            if fresh.is_none() {
                fresh = subscribe_status(&env, round);
            }
            fresh.as_ref()?.find(|s| s.voltage.is_finite())?;
            parts.insert("data", t_up.elapsed().as_secs_f64());
            Some(())
        });
        let logs: String = nodes.iter().map(|n| format!("--- {}\n{}", n.name, n.log())).collect();
        if done.is_none() {
            panic!(
                "restart {round}: not recovered within {:?} (so far: {parts:?}); logs in {}:\n{logs}",
                BOUND + Duration::from_secs(20),
                env.dir.display()
            );
        }
        for n in &mut nodes {
            assert!(n.exited().is_none(), "restart {round}: {} exited ({:?}):\n{}", n.name, n.status, n.log());
        }
        let t = parts["data"].max(parts["registered"]).max(parts["params"]);
        if recovery.iter().all(|r| *r < t) {
            worst_part = format!("{parts:?}");
        }
        recovery.push(t);
        since_kill.push(t_kill.elapsed().as_secs_f64() - (t_up.elapsed().as_secs_f64() - t));
        // Nothing learned was lost: the old learner's last status is the table it saved.
        if poll(Duration::from_secs(5), || sub.is_closed().then_some(())).is_some() {
            if let Some(last) = sub.last() {
                let (p, d) = energy_table_q(&table);
                // The new learner may have learned and saved since: compare only if it has not.
                let new_first = fresh.as_ref().and_then(|f| f.msgs.lock().unwrap().first().map(|(_, m)| m.clone()));
                if new_first.is_some_and(|s| s.online_updates == 0)
                    || (p.clone(), d.clone()) == (last.q_play.clone(), last.q_dock.clone())
                {
                    assert_eq!(
                        (p, d),
                        (last.q_play.clone(), last.q_dock.clone()),
                        "restart {round}: the saved table is not the old learner's last"
                    );
                    checked_tables += 1;
                }
            }
        }
        sub = fresh.unwrap();
        println!(
            "restart {round}: recovered {t:.2} s after the new master answered ({:.2} s after the kill): {parts:?}",
            since_kill.last().unwrap()
        );
        std::thread::sleep(Duration::from_millis(500));
    }
    if restarts > 0 {
        // Otherwise "the wheels stopped" proved nothing.
        assert!(moving_before > 0, "the robot never moved before an outage: the wheel check is void");
    }
    let worst = recovery.iter().cloned().fold(0.0, f64::max);
    let worst_kill = since_kill.iter().cloned().fold(0.0, f64::max);
    let med = median(&mut recovery.clone());
    let med_kill = median(&mut since_kill.clone());
    println!(
        "master restarts: {restarts}; recovery after the new master answered: median {med:.2} s, worst {worst:.2} s \
         ({worst_part}); after the kill: median {med_kill:.2} s, worst {worst_kill:.2} s; saved table = last \
         learned table checked {checked_tables} times"
    );
    let restarted: usize = nodes.iter().map(|n| n.log().matches("restarted by its supervisor").count()).sum();
    println!("worker restarts logged: {restarted} (4 nodes x {restarts} restarts)");
    assert!(worst <= BOUND.as_secs_f64(), "worst recovery {worst:.2} s exceeds {BOUND:?}");
    for mut n in nodes {
        let s = n.interrupt(Duration::from_secs(15));
        assert!(s.is_some_and(|s| s.success()), "{} on SIGINT: {s:?}\n{}", n.name, n.log());
    }
    core.take().unwrap().kill();
    let _ = std::fs::remove_dir_all(&env.dir);
}
