//! A trial recorded with `rosbag record` and played back with `rosbag play --clock` into the two
//! learners gives the same decisions and the same tables.
//!
//! Live: a roscore of the test's own, the mock robot (its own `person` shortcut, the fast
//! personas of tests/, no vision), the bridge and both learners (fixed seeds, empty data
//! folders, online energy learning, a battery 2400 times faster than real) run for `TRIAL`;
//! `rosbag record` takes the learners' inputs and outputs. Then the mock stops and the bridge
//! runs on for `TAIL` (its motion states keep `/clock` going in the replay while the last
//! episode times out and the battery data goes stale), the bridge stops, the recorder stops, and the learners stop (and save).
//!
//! Replay: a fresh roscore with `/use_sim_time` true, only the two learners (same seeds, fresh
//! empty data folders), and `rosbag play --clock` of the learners' inputs alone: `battery_voltage`,
//! `motion_state`, `person`, `touch` and the recorded `energy/decision` (the engagement learner's
//! input; the replayed battery learner's own decisions go to `replay/energy/decision`, so that
//! each learner is fed exactly what it was fed live).
//!
//! Compared: the battery learner's decisions (action, level), the engagement learner's actions
//! (seq, person, state, action and the header stamp, which is the stamp of the input it was
//! chosen on), and every table file, byte for byte.
//!
//! `MIRO_RL_BAG_REPLAY_SEED` gives the replayed learners another seed (the test must then fail:
//! that is how it was shown to be able to). Needs ROS 1 with rosbag (python3-rosbag); fails (does
//! not skip) without it.

mod faults;

use std::collections::{BTreeMap, BTreeSet};
use std::fs::{self, File};
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::Child;
use std::time::{Duration, Instant};

use faults::{merge, poll, signal, st, yaml_value, Core, Env, Node, RawSub};
use miro_rl_nodes::msgs::miro_rl_msgs::{
    EnergyDecision, EnergyStatus, EngagementAction, EngagementStatus, MotionState,
};
use miro_rl_nodes::supervise::xmlrpc::{self, Value};

const MOCK: &str = env!("CARGO_BIN_EXE_mock_miro");
const BRIDGE: &str = env!("CARGO_BIN_EXE_miro_bridge");
const BATTERY: &str = env!("CARGO_BIN_EXE_battery_learner");
const ENGAGEMENT: &str = env!("CARGO_BIN_EXE_engagement_learner");
const NS: &str = "/miro";
const SEED: i32 = 7;
/// How long the mock robot runs.
const TRIAL: Duration = Duration::from_secs(45);
/// How long the bridge runs on after the mock stops: well past the battery learner's
/// `battery_stale_after` (5 s: the decision is sent again marked stale) and the last episode's
/// `person_timeout` (3 s in tests/engagement_fast.yaml), so both happen in the live run and in
/// the replay alike, whatever the scheduling.
const TAIL: Duration = Duration::from_secs(7);
/// The battery: 1200 battery seconds per real second (full to flat in about 18-36 s).
const TIME_SCALE: f64 = 1200.0;
/// The learners' `~reorder_window`: how late (in ROS time) an input may arrive after its stamp
/// and still be taken in stamp order. Generous: this machine may be loaded, and in the replay an
/// input goes through the recorder and the player before it reaches a learner.
const REORDER_WINDOW: f64 = 0.5;
/// What the learners read (relative to `NS`); the recorder takes these and `OUTPUTS`.
const INPUTS: [&str; 5] = ["battery_voltage", "motion_state", "person", "touch", "energy/decision"];
const OUTPUTS: [&str; 4] = ["engagement/action", "energy/status", "engagement/status", "behaviour/status"];

fn repo(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").join(p)
}

fn full(t: &str) -> String {
    format!("{NS}/{t}")
}

/// The learners' params, as mock.launch would set them, with data folders under `dir`.
fn learner_params(env: &Env, dir: &Path, seed: i32) {
    let path = |p: &Path| Value::String(p.display().to_string());
    env.set_param(
        &full("battery_learner"),
        merge(
            yaml_value(&repo("config/energy.yaml")),
            st(vec![
                ("robot", "miro".into()),
                ("data_dir", path(&dir.join("energy"))),
                ("learn_online", Value::Bool(true)),
                ("seed", Value::Int(seed)),
                ("save_period", Value::Double(5.0)),
                ("status_rate", Value::Double(2.0)),
                ("reorder_window", Value::Double(REORDER_WINDOW)),
            ]),
        ),
    );
    env.set_param(
        &full("engagement_learner"),
        merge(
            yaml_value(&repo("tests/engagement_fast.yaml")),
            st(vec![
                ("robot", "miro".into()),
                ("data_dir", path(&dir.join("engagement"))),
                ("seed", Value::Int(seed)),
                ("save_period", Value::Double(5.0)),
                ("reorder_window", Value::Double(REORDER_WINDOW)),
            ]),
        ),
    );
}

fn robot_params(env: &Env) {
    let personas = ["tests/persona_fast_alice.yaml", "tests/persona_fast_bob.yaml"]
        .iter()
        .map(|p| Value::String(repo(p).display().to_string()))
        .collect();
    env.set_param(
        &full("mock_miro"),
        merge(
            merge(yaml_value(&repo("config/mock.yaml")), yaml_value(&repo("config/dock.yaml"))),
            st(vec![
                ("robot", "miro".into()),
                ("battery", st(vec![("time_scale", Value::Double(TIME_SCALE))])),
                ("personas", Value::Array(personas)),
                ("publish_person", Value::Bool(true)),
                ("mics", Value::Bool(false)),
                ("seed", Value::Int(SEED)),
            ]),
        ),
    );
    env.set_param(
        &full("miro_bridge"),
        merge(
            merge(yaml_value(&repo("config/bridge.yaml")), yaml_value(&repo("config/dock.yaml"))),
            st(vec![("robot", "miro".into())]),
        ),
    );
}

/// `rosbag` (record or play) in a process group of its own, so that SIGINT reaches the C++
/// recorder or player behind the Python front end.
struct Bag {
    child: Child,
    log: PathBuf,
}

impl Bag {
    fn start(env: &Env, name: &str, args: &[String]) -> Bag {
        let log = env.dir.join(format!("{name}.log"));
        let out = File::create(&log).unwrap();
        let child = env
            .command("rosbag")
            .args(args)
            .process_group(0)
            .stdout(out.try_clone().unwrap())
            .stderr(out)
            .spawn()
            .unwrap_or_else(|e| panic!("cannot run rosbag (python3-rosbag, scripts/install-deps.sh): {e}"));
        Bag { child, log }
    }

    fn log(&self) -> String {
        fs::read_to_string(&self.log).unwrap_or_default()
    }

    fn wait(&mut self, timeout: Duration) -> bool {
        poll(timeout, || self.child.try_wait().unwrap()).is_some_and(|s| s.success())
    }

    fn interrupt(&mut self, timeout: Duration) {
        signal(-(self.child.id() as i32), "INT");
        if poll(timeout, || self.child.try_wait().unwrap()).is_none() {
            panic!("rosbag did not stop within {timeout:?} of SIGINT:\n{}", self.log());
        }
    }
}

impl Drop for Bag {
    fn drop(&mut self) {
        signal(-(self.child.id() as i32), "KILL");
        let _ = self.child.wait();
    }
}

/// Whether `node` (full name) is registered with at least `pubs` publishers and all `subs`.
fn registered(env: &Env, node: &str, pubs: &[String], subs: &[String]) -> bool {
    let Some(g) = env.graph() else { return false };
    let has = |kind: &str, topic: &String, who: &dyn Fn(&str) -> bool| {
        g.iter().any(|(n, set)| who(n) && set.contains(&(kind.to_string(), topic.clone())))
    };
    let me = |n: &str| n == node || (node == "record" && n.contains("record"));
    pubs.iter().all(|t| has("pub", t, &me)) && subs.iter().all(|t| has("sub", t, &me))
}

/// The topics the recorder (roscpp: its slave API has getBusInfo) has an inbound connection on.
fn recorder_inbound(env: &Env) -> Option<BTreeSet<String>> {
    let g = env.graph()?;
    let name = g.keys().find(|n| n.contains("record"))?;
    let uri = env.call("lookupNode", &[name.as_str().into()]).ok()?;
    let info = xmlrpc::ros_call(uri.as_str()?, "getBusInfo", &["/bag_test".into()], Duration::from_secs(2)).ok()?;
    let topics = info.as_array()?.iter().filter_map(|c| {
        let c = c.as_array()?;
        (c.get(2)?.as_str()? == "i").then(|| c.get(4)?.as_str().map(String::from))?
    });
    Some(topics.collect())
}

fn connect<T: rosrust::Message + Send + 'static>(env: &Env, topic: &str, caller: &str) -> RawSub<T> {
    poll(Duration::from_secs(30), || {
        let uri = env.publishers(topic).into_iter().next()?;
        RawSub::connect(&uri, topic, caller)
    })
    .unwrap_or_else(|| panic!("cannot subscribe to {topic}; logs in {}", env.dir.display()))
}

/// What a run of the learners produced.
#[derive(Debug, PartialEq)]
struct Outcome {
    /// (action, level) of every energy decision.
    decisions: Vec<(String, u8)>,
    /// (seq, person, state, action, stamp in ns) of every engagement action.
    actions: Vec<(u64, String, String, String, i64)>,
    /// Every table file (learner/file name) and its bytes.
    tables: BTreeMap<String, Vec<u8>>,
}

fn outcome(dec: &RawSub<EnergyDecision>, act: &RawSub<EngagementAction>, dir: &Path) -> Outcome {
    let decisions = dec.msgs.lock().unwrap().iter().map(|(_, d)| (d.action.clone(), d.level)).collect();
    let actions = act
        .msgs
        .lock()
        .unwrap()
        .iter()
        .map(|(_, a)| (a.seq, a.person.clone(), a.state.clone(), a.action.clone(), a.header.stamp.nanos()))
        .collect();
    let mut tables = BTreeMap::new();
    for learner in ["energy", "engagement"] {
        for e in fs::read_dir(dir.join(learner)).unwrap().flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            if name.ends_with(".yaml") {
                tables.insert(format!("{learner}/{name}"), fs::read(e.path()).unwrap());
            }
        }
    }
    Outcome { decisions, actions, tables }
}

fn stop_learners(nodes: &mut [Node]) {
    for n in nodes.iter_mut() {
        let s = n.interrupt(Duration::from_secs(15));
        assert!(s.is_some_and(|s| s.success()), "{} did not stop cleanly ({s:?}):\n{}", n.name, n.log());
    }
}

fn live(bag: &Path) -> Outcome {
    let env = Env::new("bag_replay_live");
    let _core = Core::start(&env, 0);
    let data = env.dir.join("data");
    learner_params(&env, &data, SEED);
    robot_params(&env);

    let topics: Vec<String> = INPUTS.iter().chain(&OUTPUTS).map(|t| full(t)).collect();
    let mut args = vec!["record".to_string(), "-O".into(), bag.display().to_string()];
    args.extend(topics.iter().cloned());
    let mut record = Bag::start(&env, "record", &args);
    poll(Duration::from_secs(30), || registered(&env, "record", &[], &topics).then_some(()))
        .unwrap_or_else(|| panic!("rosbag record did not subscribe within 30 s:\n{}", record.log()));

    let mut learners = vec![
        Node::start(&env, BATTERY, NS, "battery_learner", &[], &[]),
        Node::start(&env, ENGAGEMENT, NS, "engagement_learner", &[], &[]),
    ];
    let t = |v: &[&str]| v.iter().map(|s| full(s)).collect::<Vec<_>>();
    poll(Duration::from_secs(60), || {
        (registered(&env, &full("battery_learner"), &t(&["energy/decision"]), &t(&["battery_voltage", "motion_state"]))
            && registered(
                &env,
                &full("engagement_learner"),
                &t(&["engagement/action"]),
                &t(&["person", "touch", "energy/decision"]),
            ))
        .then_some(())
    })
    .unwrap_or_else(|| panic!("the learners did not come up within 60 s; logs in {}", env.dir.display()));
    let dec = connect::<EnergyDecision>(&env, &full("energy/decision"), "/bag_test_decisions");
    let act = connect::<EngagementAction>(&env, &full("engagement/action"), "/bag_test_actions");

    let energy_status = connect::<EnergyStatus>(&env, &full("energy/status"), "/bag_test_energy_status");
    let engagement_status =
        connect::<EngagementStatus>(&env, &full("engagement/status"), "/bag_test_engagement_status");
    let mut bridge = Node::start(&env, BRIDGE, NS, "miro_bridge", &[], &[]);
    let bridge_topics = t(&["battery_voltage", "touch", "motion_state"]);
    poll(Duration::from_secs(60), || registered(&env, &full("miro_bridge"), &bridge_topics, &[]).then_some(()))
        .unwrap_or_else(|| panic!("the bridge did not come up within 60 s:\n{}", bridge.log()));
    let motion = connect::<MotionState>(&env, &full("motion_state"), "/bag_test_motion_state");
    // Its subscribers connect: the recorder to all three topics, each learner has taken a
    // motion state (the bridge reports one every few control ticks).
    poll(Duration::from_secs(30), || {
        let recorder = recorder_inbound(&env).is_some_and(|i| bridge_topics.iter().all(|t| i.contains(t)));
        let battery = energy_status.find(|s| s.motion_state_age.is_finite()).is_some();
        let engagement = engagement_status.find(|s| s.motion_state_age.is_finite()).is_some();
        (recorder && battery && engagement).then_some(())
    })
    .unwrap_or_else(|| {
        panic!("the recorder and the learners did not connect to the bridge within 30 s:\n{}", record.log())
    });
    let started = Instant::now();
    let mut mock = Node::start(&env, MOCK, NS, "mock_miro", &[], &[]);
    std::thread::sleep(TRIAL);
    assert!(mock.exited().is_none(), "the mock exited during the trial:\n{}", mock.log());
    mock.interrupt(Duration::from_secs(15));
    std::thread::sleep(TAIL);
    bridge.interrupt(Duration::from_secs(15));
    // The bridge has sent its last messages once it has closed its connections (what it sent
    // before is on the recorder's and the learners' connections too). Any it sent after the
    // recorder stops would be repeats of its last motion state, which decide nothing.
    poll(Duration::from_secs(20), || motion.is_closed().then_some(()))
        .unwrap_or_else(|| panic!("the stopped bridge kept its motion_state connection open:\n{}", bridge.log()));
    record.interrupt(Duration::from_secs(20));
    stop_learners(&mut learners);
    println!("live trial: {:.1} s from the mock's start to the recorder's stop", started.elapsed().as_secs_f64());
    assert!(bag.is_file(), "no bag was written:\n{}", record.log());
    outcome(&dec, &act, &data)
}

/// Replays `bag` into fresh learners seeded `seed`; `expect` is the live outcome's number of
/// decisions and actions, which the replay is given until a deadline to reach before the
/// learners stop (they take what is left in their reorder buffers as they stop).
fn replay(bag: &Path, seed: i32, expect: (usize, usize)) -> Outcome {
    let env = Env::new("bag_replay_replay");
    let _core = Core::start(&env, 0);
    env.set_param("/use_sim_time", Value::Bool(true));
    let data = env.dir.join("data");
    learner_params(&env, &data, seed);
    let mut learners = vec![
        Node::start(&env, BATTERY, NS, "battery_learner", &["energy/decision:=replay/energy/decision".into()], &[]),
        Node::start(&env, ENGAGEMENT, NS, "engagement_learner", &[], &[]),
    ];
    let t = |v: &[&str]| v.iter().map(|s| full(s)).collect::<Vec<_>>();
    poll(Duration::from_secs(60), || {
        (registered(&env, &full("battery_learner"), &t(&["replay/energy/decision"]), &t(&["motion_state"]))
            && registered(&env, &full("engagement_learner"), &t(&["engagement/action"]), &t(&["energy/decision"])))
        .then_some(())
    })
    .unwrap_or_else(|| panic!("the learners did not come up within 60 s; logs in {}", env.dir.display()));
    let dec = connect::<EnergyDecision>(&env, &full("replay/energy/decision"), "/bag_test_decisions");
    let act = connect::<EngagementAction>(&env, &full("engagement/action"), "/bag_test_actions");

    let started = Instant::now();
    let mut args: Vec<String> =
        vec!["play".into(), "--clock".into(), "--wait-for-subscribers".into(), "-d".into(), "1".into()];
    args.push(bag.display().to_string());
    args.push("--topics".into());
    args.extend(INPUTS.iter().map(|t| full(t)));
    let mut play = Bag::start(&env, "play", &args);
    let limit = TRIAL + TAIL + Duration::from_secs(60);
    assert!(play.wait(limit), "rosbag play failed or took longer than {limit:?}:\n{}", play.log());
    println!("replay: rosbag play took {:.1} s", started.elapsed().as_secs_f64());
    let reached = || dec.msgs.lock().unwrap().len() >= expect.0 && act.msgs.lock().unwrap().len() >= expect.1;
    if poll(Duration::from_secs(10), || reached().then_some(())).is_none() {
        println!("replay: fewer decisions or actions than live 10 s after the bag ended (compared below)");
    }
    stop_learners(&mut learners);
    outcome(&dec, &act, &data)
}

#[test]
fn a_rosbag_replay_gives_the_same_decisions_and_tables() {
    let bag_dir = faults::scratch("bag_replay");
    let bag = bag_dir.join("trial.bag");
    let t0 = Instant::now();
    let live = live(&bag);
    let seed = std::env::var("MIRO_RL_BAG_REPLAY_SEED").ok().map_or(SEED, |s| s.parse().expect("a seed"));
    let replayed = replay(&bag, seed, (live.decisions.len(), live.actions.len()));
    let bytes = fs::metadata(&bag).map(|m| m.len()).unwrap_or(0);
    println!(
        "live: {} energy decisions ({} go_to_dock), {} engagement actions, {} tables; bag {} kB; {:.1} s in all",
        live.decisions.len(),
        live.decisions.iter().filter(|d| d.0 == "go_to_dock").count(),
        live.actions.len(),
        live.tables.len(),
        bytes / 1000,
        t0.elapsed().as_secs_f64()
    );
    // The premise: the trial made the learners decide and learn.
    assert!(
        live.decisions.iter().any(|d| d.0 == "go_to_dock") && live.decisions.iter().any(|d| d.0 == "play"),
        "the trial never sent the robot to the dock and back: {:?}",
        live.decisions
    );
    assert!(live.actions.len() >= 10, "only {} engagement actions in the trial", live.actions.len());
    assert!(live.tables.contains_key("energy/energy.yaml"), "no energy table: {:?}", live.tables.keys());
    assert!(live.tables.len() >= 3, "no person tables: {:?}", live.tables.keys());
    assert_eq!(replayed.decisions, live.decisions, "the replayed battery learner decided otherwise");
    assert_eq!(replayed.actions, live.actions, "the replayed engagement learner acted otherwise");
    assert_eq!(
        replayed.tables.keys().collect::<Vec<_>>(),
        live.tables.keys().collect::<Vec<_>>(),
        "different table files"
    );
    for (name, bytes) in &live.tables {
        assert!(
            replayed.tables[name] == *bytes,
            "{name} differs:\nlive:\n{}\nreplayed:\n{}",
            String::from_utf8_lossy(bytes),
            String::from_utf8_lossy(&replayed.tables[name])
        );
    }
    let _ = fs::remove_dir_all(&bag_dir);
}
