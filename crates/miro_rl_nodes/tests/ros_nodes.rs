//! The nodes as processes on a ROS master of their own: tables persist across restarts and
//! survive kill -9, corrupt tables are refused and left alone, and the battery learner decides
//! from the voltage and refuses bad readings.
//!
//! Each test starts its own ROS master on a free loopback port (in a child process: see
//! `support`), so they never touch a master on 11311 and can run in parallel. They need ROS 1
//! installed and FAIL (they do not skip) when `rosmaster` cannot be found.

mod support;

use std::collections::BTreeSet;
use std::path::Path;
use std::time::{Duration, Instant};

use miro_rl_core::energy;
use miro_rl_core::engagement;
use miro_rl_core::table_file::{TableFile, TableKind};
use miro_rl_core::QTable;
use miro_rl_nodes::msgs::{miro_rl_msgs, std_msgs};
use miro_rl_store::load_table;
use support::{isolated, publisher, read, trigger, wait_until, Feeder, Inbox};

const BATTERY: &str = env!("CARGO_BIN_EXE_battery_learner");
const ENGAGEMENT: &str = env!("CARGO_BIN_EXE_engagement_learner");
/// How long to wait for anything the nodes should do at once (generous: 2 shared cores).
const T: Duration = Duration::from_secs(20);
const TEST_TIMEOUT: Duration = Duration::from_secs(120);

fn args(dir: &Path, rest: &[&str]) -> Vec<String> {
    let mut a = vec![format!("_data_dir:={}", dir.display())];
    a.extend(rest.iter().map(|s| s.to_string()));
    a
}

/// The playing rows of an energy table file, as the node's status reports them.
fn energy_q(path: &Path) -> (Vec<f64>, Vec<f64>, TableFile) {
    let (file, table) = load_table(path, TableKind::Energy, &energy::state_labels(), &energy::action_labels())
        .unwrap_or_else(|e| panic!("the energy table does not load: {e}"));
    let (play, dock) = energy::playing_q(&table);
    (play.to_vec(), dock.to_vec(), file)
}

fn status_q(s: &miro_rl_msgs::EnergyStatus) -> (Vec<f64>, Vec<f64>) {
    (s.q_play.clone(), s.q_dock.clone())
}

fn volts(v: f32) -> miro_rl_msgs::BatteryVoltage {
    let header = std_msgs::Header { stamp: rosrust::now(), ..Default::default() };
    miro_rl_msgs::BatteryVoltage { header, voltage: v }
}

/// Alternating levels 6 and 2 (with smoothing 1 and no hysteresis every reading is a new state,
/// so an online learner makes one Q-update per reading).
fn alternating(i: u64) -> miro_rl_msgs::BatteryVoltage {
    volts(if i.is_multiple_of(2) { 5.3 } else { 4.5 })
}

const ONLINE: [&str; 4] =
    ["_learn_online:=true", "_online_epsilon:=0.0", "_voltage_smoothing:=1.0", "_voltage_hysteresis:=0.0"];

/// The latest status once the node has had `quiet` without input.
fn settled<T: rosrust::Message>(inbox: &Inbox<T>, quiet: Duration) -> T {
    std::thread::sleep(quiet);
    inbox.last().expect("a status")
}

#[test]
fn battery_table_persists_across_restart() {
    isolated("battery_table_persists_across_restart", TEST_TIMEOUT, |g| {
        let data = g.dir.join("data");
        let table = data.join("energy.yaml");
        let mut a = args(&data, &ONLINE);
        a.extend(["_save_period:=0".to_string(), "_status_rate:=20".to_string()]);
        let status = Inbox::<miro_rl_msgs::EnergyStatus>::subscribe("/energy/status");
        let feed = Feeder::start(
            &publisher::<miro_rl_msgs::BatteryVoltage>("/battery_voltage"),
            Duration::from_millis(20),
            alternating,
        );
        feed.pause();

        let mut node = g.node(BATTERY, "battery_learner", &a);
        let trained = status.wait(T, "the first energy status", |_| true);
        assert!(table.is_file(), "the node saves its table at start, but {} is missing", table.display());

        // Learn online, then save through ~save: the file holds what the node reports.
        feed.resume();
        status.wait(T, "20 online updates", |s| s.online_updates >= 20);
        feed.pause();
        let learned = settled(&status, Duration::from_millis(300));
        assert_ne!(
            status_q(&learned),
            status_q(&trained),
            "online learning changed no Q-value: this test proves nothing"
        );
        let r = trigger("/battery_learner/save");
        assert!(r.success, "~save failed: {}", r.message);
        assert!(r.message.contains(&table.display().to_string()), "~save does not say where it saved: {}", r.message);
        let (play, dock, _) = energy_q(&table);
        assert_eq!((play, dock), status_q(&learned), "~save wrote a table other than the node's");

        // Learn more, then SIGINT: a clean exit must save.
        feed.resume();
        status.wait(T, "20 more online updates", |s| s.online_updates >= learned.online_updates + 20);
        feed.pause();
        let last = settled(&status, Duration::from_millis(300));
        assert_ne!(status_q(&last), status_q(&learned));
        let exit = node.interrupt(Duration::from_secs(10));
        assert!(exit.success(), "battery_learner exited with {exit} on SIGINT:\n{}", node.log());
        let (play, dock, file) = energy_q(&table);
        assert_eq!((play, dock), status_q(&last), "the table saved on SIGINT is not the node's last table");

        // Restart: it must load that table (a freshly trained one would equal `trained`).
        status.clear();
        let mut node = g.node(BATTERY, "battery_learner", &a);
        let back = status.wait(T, "the restarted node's first status", |s| s.online_updates == 0);
        assert_eq!(status_q(&back), status_q(&last), "the restarted node does not report the saved Q-values");
        assert_eq!(back.episodes, file.episodes);
        assert_eq!(back.episodes, last.episodes);
        let exit = node.interrupt(Duration::from_secs(10));
        assert!(exit.success(), "{exit}:\n{}", node.log());
    });
}

#[test]
fn engagement_tables_persist_across_restart() {
    isolated("engagement_tables_persist_across_restart", TEST_TIMEOUT, |g| {
        let data = g.dir.join("data");
        let alice = data.join("engagement_alice.yaml");
        let a = args(
            &data,
            &[
                "_engagement:={persons: [alice], unknown_person: ignore, person_timeout: 5.0}",
                "_seed:=7",
                "_save_period:=0",
                "_status_rate:=20",
            ],
        );
        let status = Inbox::<miro_rl_msgs::EngagementStatus>::subscribe("/engagement/status");
        let actions = Inbox::<miro_rl_msgs::EngagementAction>::subscribe("/engagement/action");
        let touch = publisher::<miro_rl_msgs::TouchEvent>("/touch");
        let person = publisher::<miro_rl_msgs::Person>("/person");
        let feed = Feeder::start(&person, Duration::from_millis(100), |_| miro_rl_msgs::Person {
            id: "alice".into(),
            confidence: 0.9,
            ..Default::default()
        });
        feed.pause();

        let mut node = g.node(ENGAGEMENT, "engagement_learner", &a);
        status.wait(T, "a status listing alice", |s| s.persons == ["alice"]);
        assert!(alice.is_file(), "the node saves every table at start, but {} is missing", alice.display());
        feed.resume();
        actions.wait(T, "the first action of alice's episode", |m| m.person == "alice");
        touch.wait_for_subscribers(Some(T)).expect("engagement_learner subscribes to touch");
        for k in 1..=3 {
            let n = actions.len();
            touch.send(miro_rl_msgs::TouchEvent { kind: "head_pat".into(), ..Default::default() }).unwrap();
            // A head pat rewards the action under way, ends its step and starts the next one.
            wait_until(T, format!("the action after head pat {k}"), || (actions.len() > n).then_some(()));
        }
        let learned = status.wait(T, "three rewarded steps", |s| s.person == "alice" && s.episode_steps >= 3);
        assert!(learned.q.iter().any(|q| *q > 0.0), "three head pats learned nothing: {:?}", learned.q);

        feed.pause();
        let last = settled(&status, Duration::from_millis(300));
        let exit = node.interrupt(Duration::from_secs(10));
        assert!(exit.success(), "engagement_learner exited with {exit} on SIGINT:\n{}", node.log());
        let (file, table) =
            load_table(&alice, TableKind::Engagement, &engagement::state_labels(), &engagement::action_labels())
                .unwrap_or_else(|e| panic!("alice's table does not load: {e}"));
        let saved: Vec<f64> = table.rows().flatten().copied().collect();
        assert_eq!(saved, last.q, "the table saved on SIGINT is not the one the node reported");
        assert_eq!(file.person.as_deref(), Some("alice"));
        assert_eq!(file.temperature, Some(last.temperature));

        // Restart; alice is seen again: the episode runs on her saved table.
        status.clear();
        let mut node = g.node(ENGAGEMENT, "engagement_learner", &a);
        status.wait(T, "the restarted node's first status", |_| true);
        feed.resume();
        let back = status.wait(T, "alice's episode after the restart", |s| s.person == "alice" && s.episode_steps == 0);
        assert_eq!(back.q, last.q, "the restarted node does not use alice's saved Q-values");
        assert_eq!(back.temperature, last.temperature);
        feed.pause();
        let exit = node.interrupt(Duration::from_secs(10));
        assert!(exit.success(), "{exit}:\n{}", node.log());
    });
}

#[test]
fn battery_table_survives_kill_9() {
    isolated("battery_table_survives_kill_9", TEST_TIMEOUT, |g| {
        let data = g.dir.join("data");
        let table = data.join("energy.yaml");
        let mut a = args(&data, &ONLINE);
        // Saves up to 100 times a second while it learns from every reading; status at the
        // highest rate accepted (100 was silently taken as 50 before the clamp was removed).
        a.extend(["_save_period:=0.01".to_string(), "_status_rate:=50".to_string()]);
        let status = Inbox::<miro_rl_msgs::EnergyStatus>::subscribe("/energy/status");
        let feed = Feeder::start(
            &publisher::<miro_rl_msgs::BatteryVoltage>("/battery_voltage"),
            Duration::from_millis(5),
            alternating,
        );
        feed.pause();
        let mut jitter = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).unwrap().as_nanos() as u64;
        let mut previous: Option<(Vec<f64>, Vec<f64>)> = None;
        let mut versions = BTreeSet::new();
        let mut reads = 0u64;
        const ROUNDS: usize = 6;
        for round in 0..ROUNDS {
            status.clear();
            let mut node = g.node(BATTERY, "battery_learner", &a);
            let first = status.wait(T, format!("round {round}: the node's first status"), |s| s.online_updates == 0);
            if let Some(q) = &previous {
                assert_eq!(&status_q(&first), q, "round {round}: the node did not start from the table kill -9 left");
            }
            feed.resume();
            status.wait(T, format!("round {round}: online learning"), |s| s.online_updates >= 5);
            // While it saves, every read sees a whole table; then kill -9 at a random moment.
            jitter = jitter.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            let until = Instant::now() + Duration::from_millis(100 + (jitter >> 33) % 400);
            while Instant::now() < until {
                energy_q(&table);
                reads += 1;
            }
            let exit = node.kill9();
            assert!(!exit.success());
            feed.pause();
            let (play, dock, _) = energy_q(&table);
            versions.insert(read(&table));
            previous = Some((play, dock));
        }
        assert!(
            versions.len() >= ROUNDS / 2,
            "the table on disk changed only {} times in {ROUNDS} runs: the node does not save periodically",
            versions.len()
        );
        let leftovers: Vec<String> = std::fs::read_dir(&data)
            .unwrap()
            .filter_map(|e| e.ok()?.file_name().into_string().ok())
            .filter(|n| n != "energy.yaml")
            .collect();
        println!("{reads} reads during saves, all whole tables; {} versions; left over: {leftovers:?}", versions.len());
    });
}

/// A valid all-zero table file of `kind` (for `person`).
fn table_yaml(kind: TableKind, person: Option<&str>) -> String {
    let (states, actions) = match kind {
        TableKind::Energy => (energy::state_labels(), energy::action_labels()),
        TableKind::Engagement => (engagement::state_labels(), engagement::action_labels()),
    };
    let q = QTable::new(states.len(), actions.len());
    let mut f = TableFile::new(kind, states, actions, vec![], &q);
    f.person = person.map(str::to_string);
    f.temperature = person.map(|_| 10.0);
    f.to_yaml()
}

#[test]
fn corrupt_or_mismatched_tables_are_refused_and_left_untouched() {
    isolated("corrupt_or_mismatched_tables_are_refused_and_left_untouched", TEST_TIMEOUT, |g| {
        let energy = table_yaml(TableKind::Energy, None).into_bytes();
        let alice = table_yaml(TableKind::Engagement, Some("alice")).into_bytes();
        let bob = table_yaml(TableKind::Engagement, Some("bob")).into_bytes();
        // Not UTF-8, not YAML.
        let garbage: Vec<u8> = (0..600u32).map(|i| (i.wrapping_mul(2_654_435_761) >> 13) as u8).collect();
        let half = |b: &[u8]| b[..b.len() / 2].to_vec();
        let cases: Vec<(&str, &str, &str, Vec<u8>)> = vec![
            ("garbage bytes", BATTERY, "energy.yaml", garbage.clone()),
            ("a truncated table", BATTERY, "energy.yaml", half(&energy)),
            ("an empty file", BATTERY, "energy.yaml", vec![]),
            ("an engagement table", BATTERY, "energy.yaml", alice.clone()),
            ("garbage bytes", ENGAGEMENT, "engagement_alice.yaml", garbage),
            ("a truncated table", ENGAGEMENT, "engagement_alice.yaml", half(&alice)),
            ("an energy table", ENGAGEMENT, "engagement_alice.yaml", energy),
            ("bob's table", ENGAGEMENT, "engagement_alice.yaml", bob),
        ];
        for (i, (what, bin, file, bytes)) in cases.iter().enumerate() {
            let data = g.dir.join(format!("data{i}"));
            std::fs::create_dir_all(&data).unwrap();
            let path = data.join(file);
            std::fs::write(&path, bytes).unwrap();
            let (name, extra) = if *bin == BATTERY {
                ("battery_learner", "_seed:=0")
            } else {
                ("engagement_learner", "_engagement:={persons: [alice]}")
            };
            let mut node = g.node(bin, name, &args(&data, &[extra]));
            let Some(exit) = node.wait_exit(T) else {
                panic!("{name} kept running with {what} in {}: it must refuse it", path.display());
            };
            let log = node.log();
            assert!(!exit.success(), "{name} exited 0 with {what} in {}:\n{log}", path.display());
            assert!(
                log.contains(&format!("{}: refused", path.display())),
                "{name} did not say it refused {} ({what}):\n{log}",
                path.display()
            );
            assert_eq!(&read(&path), bytes, "{name} changed {} ({what})", path.display());
            let others: Vec<_> = std::fs::read_dir(&data)
                .unwrap()
                .filter_map(|e| e.ok()?.file_name().into_string().ok())
                .filter(|n| n != file)
                .collect();
            assert!(others.is_empty(), "{name} wrote {others:?} next to the refused {}", path.display());
            println!("{name}, {what}: refused, exit {exit}, file unchanged");
        }
    });
}

#[test]
fn battery_decision_follows_voltage_and_refuses_bad_readings() {
    isolated("battery_decision_follows_voltage_and_refuses_bad_readings", TEST_TIMEOUT, |g| {
        let data = g.dir.join("data");
        let status = Inbox::<miro_rl_msgs::EnergyStatus>::subscribe("/energy/status");
        let decisions = Inbox::<miro_rl_msgs::EnergyDecision>::subscribe("/energy/decision");
        let battery = publisher::<miro_rl_msgs::BatteryVoltage>("/battery_voltage");
        // Default config (config/energy.yaml's voltage map), learning off: the greedy policy.
        let mut node = g.node(BATTERY, "battery_learner", &args(&data, &["_status_rate:=20"]));
        let first = status.wait(T, "the first energy status", |_| true);
        assert_eq!(first.threshold_level, 1, "the trained table's threshold should be level 1: {first:?}");
        assert!(
            (first.threshold_voltage - 4.4).abs() < 1e-4,
            "threshold {} V, expected 4.4 V",
            first.threshold_voltage
        );

        // Full battery: play. Repeat until it arrives (the node subscribes after it starts).
        let play = wait_until(T, "a play decision at 5.3 V", || {
            battery.send(volts(5.3)).unwrap();
            decisions.last()
        });
        assert_eq!(play.action, "play", "{play:?}");
        assert_eq!(play.level, 6);

        let refuse = |readings: &[f32], before: u64| {
            for v in readings {
                battery.send(volts(*v)).unwrap();
                std::thread::sleep(Duration::from_millis(10));
            }
            let want = before + readings.len() as u64;
            status.wait(T, format!("rejected_readings = {want}"), |s| s.rejected_readings == want)
        };
        let bad = [f32::NAN, -1.0, 1e9, f32::INFINITY, f32::NEG_INFINITY, 0.0, 2.5, 7.5];
        let s = refuse(&bad, first.rejected_readings);
        assert!((s.voltage - 5.3).abs() < 0.01, "a refused reading moved the filtered voltage: {s:?}");
        assert_eq!(s.action, "play");

        // Low battery: the filtered voltage falls through the levels; below 4.4 V it goes to dock.
        let dock = wait_until(T, "a go_to_dock decision at 4.3 V", || {
            battery.send(volts(4.3)).unwrap();
            std::thread::sleep(Duration::from_millis(30));
            decisions.last().filter(|d| d.action != "play")
        });
        assert_eq!(dock.action, "go_to_dock", "{dock:?}");
        assert_eq!(dock.level, 1, "{dock:?}");
        assert!(dock.voltage < 4.4, "{dock:?}");
        assert!(dock.q_dock > dock.q_play, "{dock:?}");
        for part in ["level 1", "Q(go_to_dock)", "go to dock below 4.40 V"] {
            assert!(dock.reason.contains(part), "the reason {:?} does not say {part:?}", dock.reason);
        }
        let actions: Vec<String> = decisions.all().into_iter().map(|d| d.action).collect();
        assert_eq!(actions, ["play", "go_to_dock"], "one decision per change, nothing in between");

        // Absurd readings (1e9 V would read as a full battery) change nothing.
        let before = status.last().unwrap();
        let s = refuse(&[1e9, f32::NAN, -3.0, 100.0], before.rejected_readings);
        std::thread::sleep(Duration::from_millis(300));
        assert_eq!(decisions.len(), 2, "a refused reading changed the decision: {:?}", decisions.last());
        let s = status.last().unwrap_or(s);
        assert_eq!(s.action, "go_to_dock");
        assert_eq!(s.level, 1);
        assert!(s.voltage.is_finite() && s.voltage < 4.4, "{s:?}");
        let exit = node.interrupt(Duration::from_secs(10));
        assert!(exit.success(), "{exit}:\n{}", node.log());
    });
}

#[test]
fn refused_params_are_named_and_nothing_is_written() {
    isolated("refused_params_are_named_and_nothing_is_written", TEST_TIMEOUT, |g| {
        // One node name a case: params stay on the master after a node exits.
        let cases: [(&str, &str, &[&str], &str); 5] = [
            (BATTERY, "battery0", &["_seed:=-3"], "param /battery0/seed: -3 is negative"),
            (ENGAGEMENT, "engagement1", &["_seed:=-1"], "param /engagement1/seed: -1 is negative"),
            (BATTERY, "battery2", &["_online_epsilon:=1.5"], "param /battery2/online_epsilon: 1.5 is outside [0, 1]"),
            (
                ENGAGEMENT,
                "engagement3",
                &["_engagement:={person_timeout: -2.0}"],
                "param /engagement3/engagement/person_timeout: -2 is outside",
            ),
            (
                ENGAGEMENT,
                "engagement4",
                &["_person_timeout:=2.0"],
                "param /engagement4/person_timeout: no longer read: set /engagement4/engagement/person_timeout instead",
            ),
        ];
        for (i, (bin, name, extra, says)) in cases.iter().enumerate() {
            let data = g.dir.join(format!("data{i}"));
            let mut node = g.node(bin, name, &args(&data, extra));
            let Some(exit) = node.wait_exit(T) else { panic!("{name} {extra:?} kept running: it must refuse it") };
            let log = node.log();
            assert_eq!(exit.code(), Some(1), "{name} {extra:?}:\n{log}");
            assert!(log.contains(says), "{name} {extra:?} does not say {says:?}:\n{log}");
            let written = std::fs::read_dir(&data).map(|d| d.count()).unwrap_or(0);
            assert_eq!(written, 0, "{name} {extra:?} wrote into {} before refusing", data.display());
            println!("{name} {extra:?}: refused, {says:?}");
        }
    });
}

#[test]
fn an_unseen_person_ends_the_episode_at_its_deadline() {
    isolated("an_unseen_person_ends_the_episode_at_its_deadline", TEST_TIMEOUT, |g| {
        let data = g.dir.join("data");
        // Status every 10 s only: the episode can end on time only if the node wakes at the
        // learner's deadline, not on a periodic tick.
        let a = args(
            &data,
            &["_engagement:={persons: [alice], unknown_person: ignore, person_timeout: 0.5}", "_status_rate:=0.1"],
        );
        let status = Inbox::<miro_rl_msgs::EngagementStatus>::subscribe("/engagement/status");
        let person = publisher::<miro_rl_msgs::Person>("/person");
        let mut node = g.node(ENGAGEMENT, "engagement_learner", &a);
        status.wait(T, "the first status", |_| true);
        person.wait_for_subscribers(Some(T)).expect("engagement_learner subscribes to person");
        let seen = |_: u64| miro_rl_msgs::Person { id: "alice".into(), confidence: 0.9, ..Default::default() };
        let feed = Feeder::start(&person, Duration::from_millis(100), seen);
        status.wait(T, "alice's episode", |s| s.person == "alice");
        std::thread::sleep(Duration::from_millis(700));
        assert_eq!(status.last().unwrap().person, "alice", "the episode ended while alice was in view");
        feed.pause();
        let last_seen = Instant::now();
        status.clear();
        status.wait(Duration::from_secs(5), "the episode's end", |s| s.person.is_empty());
        let after = last_seen.elapsed();
        println!("episode ended {:.3} s after alice was last published (timeout 0.5 s)", after.as_secs_f64());
        assert!(after >= Duration::from_millis(300), "ended {after:?} after alice was last seen: before her timeout");
        assert!(after < Duration::from_millis(2000), "ended {after:?} after alice was last seen: late");
        let exit = node.interrupt(Duration::from_secs(10));
        assert!(exit.success(), "{exit}:\n{}", node.log());
    });
}
