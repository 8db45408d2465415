//! `OnlineEnergy`: decisions, the rules outside the learning, and what a step means online.

use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

use super::*;
use crate::energy::{state_index, train, VoltageMap, MAX_LEVEL};

/// Every reading its own level (no filter, no hysteresis).
fn online(learn_online: bool, online_epsilon: f64) -> OnlineConfig {
    OnlineConfig { learn_online, online_epsilon, voltage_smoothing: 1.0, voltage_hysteresis: 0.0 }
}

fn blank(cfg: OnlineConfig) -> OnlineEnergy {
    OnlineEnergy::new(QTable::new(2 * LEVELS, 2), EnergyConfig::default(), cfg, 0)
}

fn trained(seed: u64) -> QTable {
    train(&EnergyConfig::default(), &mut Xoshiro256PlusPlus::seed_from_u64(seed)).table
}

fn rng() -> Xoshiro256PlusPlus {
    Xoshiro256PlusPlus::seed_from_u64(0)
}

/// Readings at one ROS second apart.
struct Clock(f64);

impl Clock {
    fn read(&mut self, o: &mut OnlineEnergy, v: f64, rng: &mut Xoshiro256PlusPlus) -> Option<Step> {
        self.0 += 1.0;
        o.reading_at(v, RosTime::from_secs(self.0), rng)
    }
}

const PLAYING_1: usize = 1;

#[test]
fn decision_reads_the_table() {
    let mut t = QTable::new(2 * LEVELS, 2);
    t.set(state_index(Mode::Playing, 1), 1, 5.0);
    let m = VoltageMap::default();
    let d = decide(&t, &m, 4.3, Mode::Playing);
    assert_eq!((d.action, d.level, d.q_dock, d.explored, d.rule), (EnergyAction::GoToDock, 1, 5.0, false, None));
    assert_eq!(decide(&t, &m, 4.5, Mode::Playing).action, EnergyAction::Play);
}

#[test]
fn online_learning_updates_from_observed_steps() {
    let mut rng = rng();
    let mut o = blank(online(true, 0.0));
    let s = o.reading(4.5, &mut rng).expect("the first reading is a step");
    assert_eq!((s.decision.action, s.decision.level, s.changed), (EnergyAction::Play, 2, true));
    assert!(o.reading(4.55, &mut rng).is_none(), "the same level is no step");
    let s = o.reading(4.3, &mut rng).unwrap();
    assert!(!s.changed);
    // Q(playing/2, play) += 0.1 * (100 + 0.9 * 0 - 0)
    assert_eq!(o.table().get(state_index(Mode::Playing, 2), 0), 10.0);
    let s = o.reading(4.1, &mut rng).unwrap();
    // Depleted after 2 playing steps: the safety rule sends the robot to the dock...
    assert_eq!((s.decision.action, s.decision.rule), (EnergyAction::GoToDock, Some(Rule::Safety)));
    assert_eq!(o.updates(), 1, "the depletion is learned back at the dock");
    // ... and there the penalty, -200, terminal, is learned.
    o.set_mode(Mode::Charging, &mut rng).unwrap();
    assert_eq!(o.table().get(state_index(Mode::Playing, 1), 0), -20.0);
    assert_eq!((o.updates(), o.episodes()), (2, 1));
    let st = o.status();
    assert!(st.learning && !st.frozen && st.epsilon == 0.0 && st.level == Some(0));
    // Frozen: exploit only, learn nothing.
    o.set_frozen(true);
    for v in [4.5, 4.3, 4.5, 5.3] {
        o.reading(v, &mut rng).unwrap();
    }
    assert_eq!(o.updates(), 2);
    assert!(!o.status().learning && o.status().frozen);
    // Learning off: nothing either.
    let mut off = blank(online(false, 0.5));
    for v in [4.5, 4.3, 4.5, 4.3] {
        off.reading(v, &mut rng).unwrap();
    }
    assert_eq!((off.updates(), off.status().epsilon), (0, 0.0));
}

#[test]
fn unlearned_states_keep_the_decision_in_force() {
    let mut rng = rng();
    let mut o = OnlineEnergy::new(trained(0), EnergyConfig::default(), online(false, 0.0), 200);
    let s = o.reading(4.3, &mut rng).unwrap();
    assert_eq!((s.decision.action, s.changed), (EnergyAction::GoToDock, true));
    assert!(s.reason.contains("level 1 (4.30 V) while playing"), "{}", s.reason);
    assert!(s.reason.contains("go to dock below 4.40 V"), "{}", s.reason);
    let s = o.set_mode(Mode::Charging, &mut rng).unwrap();
    assert_eq!((s.decision.action, s.changed), (EnergyAction::GoToDock, false));
    assert!(o.set_mode(Mode::Charging, &mut rng).is_none());
    assert_eq!(o.reading(4.5, &mut rng).unwrap().decision.action, EnergyAction::GoToDock);
    let s = o.reading(5.3, &mut rng).unwrap();
    assert_eq!((s.decision.action, s.changed), (EnergyAction::Play, true));
    assert_eq!(o.status().action, Some(EnergyAction::Play));
    // A new table keeps the decision in force and starts counting again.
    o.replace_table(QTable::new(2 * LEVELS, 2), 0);
    assert_eq!((o.episodes(), o.updates(), o.threshold()), (0, 0, None));
    assert_eq!(o.decision().map(|d| d.action), Some(EnergyAction::Play));
}

#[test]
fn unlearned_states_keep_the_decision_in_force_while_learning_online() {
    let mut rng = rng();
    let mut o = OnlineEnergy::new(trained(0), EnergyConfig::default(), online(true, 0.0), 200);
    assert_eq!(o.reading(4.3, &mut rng).unwrap().decision.action, EnergyAction::GoToDock);
    // Docked at level 1: the robot stays to charge.
    let s = o.set_mode(Mode::Charging, &mut rng).unwrap();
    assert_eq!(s.decision.action, EnergyAction::GoToDock, "{}", s.reason);
    assert_eq!(o.reading(4.5, &mut rng).unwrap().decision.action, EnergyAction::GoToDock);
    assert_eq!(o.reading(5.3, &mut rng).unwrap().decision.action, EnergyAction::Play);
}

#[test]
fn explorations_are_marked() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
    let mut o = OnlineEnergy::new(trained(3), EnergyConfig::default(), online(true, 1.0), 200);
    let mut explored = 0;
    for i in 0..200 {
        let v = if i % 2 == 0 { 5.3 } else { 4.5 };
        let s = o.reading(v, &mut rng).unwrap();
        let d = s.decision;
        assert_eq!(d.explored, (d.action == EnergyAction::GoToDock) != (d.q_dock > d.q_play));
        assert_eq!(d.explored, s.reason.ends_with("[exploring]"), "{}", s.reason);
        explored += usize::from(d.explored);
    }
    assert!((50..150).contains(&explored), "{explored} of 200 random actions against the table");
}

#[test]
fn a_kept_tie_is_not_an_exploration_regression() {
    // "[exploring]" was printed when a tie kept go_to_dock: explored was read off the Q-values
    // ((dock) != (q_dock > q_play)), not off the random draw.
    let mut rng = rng();
    let mut t = QTable::new(2 * LEVELS, 2);
    t.set(state_index(Mode::Playing, 2), 1, 5.0);
    let mut o = OnlineEnergy::new(t, EnergyConfig::default(), online(true, 0.0), 0);
    let s = o.reading(4.5, &mut rng).unwrap();
    assert_eq!((s.decision.action, s.decision.explored), (EnergyAction::GoToDock, false));
    // playing/3 ties at 0: the decision in force (go to dock) is kept, not explored.
    let s = o.reading(4.7, &mut rng).unwrap();
    assert_eq!(s.decision.action, EnergyAction::GoToDock, "{}", s.reason);
    assert!(!s.decision.explored && !s.reason.contains("[exploring]"), "{}", s.reason);
}

#[test]
fn at_level_0_the_safety_rule_always_docks_and_is_never_learned() {
    // A table that would play on at level 0 (the old dead end: playing/0 untrained, a tie kept
    // play down to flat), even at epsilon 1.
    let mut t = trained(0);
    t.set(state_index(Mode::Playing, 0), 0, 1000.0);
    t.set(state_index(Mode::Charging, 0), 0, 1000.0);
    let before = t.clone();
    let mut rng = rng();
    let mut o = OnlineEnergy::new(t, EnergyConfig::default(), online(true, 1.0), 200);
    for _ in 0..50 {
        let s = o.reading(4.1, &mut rng).unwrap_or_else(|| o.set_mode(Mode::Playing, &mut rng).unwrap());
        assert_eq!((s.decision.action, s.decision.rule), (EnergyAction::GoToDock, Some(Rule::Safety)));
        assert!(!s.decision.explored && s.reason.contains("[safety rule"), "{}", s.reason);
        let s = o.set_mode(Mode::Charging, &mut rng).unwrap();
        assert_eq!((s.decision.action, s.decision.rule), (EnergyAction::GoToDock, Some(Rule::Safety)));
        assert_eq!(o.status().rule, Some(Rule::Safety));
        o.reading(4.15, &mut rng);
    }
    // Nothing was learned for a state the rule decided in.
    for mode in Mode::ALL {
        assert_eq!(o.table().row(state_index(mode, 0)), before.row(state_index(mode, 0)), "{mode:?}/0");
    }
    assert_eq!(o.updates(), 0);
}

#[test]
fn docked_below_charge_until_the_robot_stays_whatever_the_table_says() {
    // The first cause of issue 14: after one visit Q(charging/1, go_to_dock) fell to -10 against
    // 0 for play, and the robot left the dock at level 1.
    let mut t = trained(0);
    for l in 1..MAX_LEVEL {
        t.set(state_index(Mode::Charging, l), 0, 0.0);
        t.set(state_index(Mode::Charging, l), 1, -10.0);
    }
    let mut rng = rng();
    let mut o = OnlineEnergy::new(t.clone(), EnergyConfig::default(), online(true, 0.0), 200);
    // A restart on the dock at level 1 too.
    o.set_mode(Mode::Charging, &mut rng);
    for v in [4.3, 4.5, 4.7, 4.9, 5.1] {
        let s = o.reading(v, &mut rng).unwrap();
        assert_eq!(s.decision.rule, Some(Rule::ChargeUntil { until: 6 }), "{}", s.reason);
        assert_eq!(s.decision.action, EnergyAction::GoToDock);
        assert!(s.reason.contains("charging until level 6"), "{}", s.reason);
    }
    let s = o.reading(5.3, &mut rng).unwrap();
    assert_eq!((s.decision.action, s.decision.rule), (EnergyAction::Play, None));
    assert_eq!(o.updates(), 0, "the rule's stays are not learned");
    // With charge_until 1 the table decides at level 1.
    let mut cfg = EnergyConfig::default();
    cfg.on_robot.charge_until = 1;
    let mut o = OnlineEnergy::new(t, cfg, online(true, 0.0), 200);
    o.set_mode(Mode::Charging, &mut rng);
    assert_eq!(o.reading(4.3, &mut rng).unwrap().decision.action, EnergyAction::Play);
}

#[test]
fn a_charge_costs_one_dock_reward_per_charge_levels_per_step() {
    // The fourth cause: each level gained while docked cost -100, so a long charge was punished
    // more than a short one. A dock step is now charge_levels_per_step (2) levels, as simulated:
    // from level 1 to full, 3 steps (1 -> 3 -> 5 -> 6), not 5.
    let mut t = trained(0);
    for l in 0..MAX_LEVEL {
        t.set(state_index(Mode::Charging, l), 1, 1000.0);
    }
    let mut cfg = EnergyConfig::default();
    cfg.on_robot.charge_until = 1;
    let mut rng = rng();
    let mut o = OnlineEnergy::new(t, cfg, online(true, 0.0), 200);
    assert_eq!(o.reading(4.3, &mut rng).unwrap().decision.action, EnergyAction::GoToDock);
    o.set_mode(Mode::Charging, &mut rng);
    let mut updates = vec![];
    for v in [4.5, 4.7, 4.9, 5.1, 5.3] {
        o.reading(v, &mut rng).unwrap();
        updates.push(o.updates());
    }
    assert_eq!(updates, [0, 1, 1, 2, 3]);
    // With charge_until 6 (the default), only the policy's step to the dock is learned.
    let mut o = OnlineEnergy::new(trained(0), EnergyConfig::default(), online(true, 0.0), 200);
    o.reading(4.3, &mut rng);
    o.set_mode(Mode::Charging, &mut rng);
    for v in [4.5, 4.7, 4.9, 5.1, 5.3] {
        o.reading(v, &mut rng).unwrap();
    }
    assert_eq!(o.updates(), 1);
}

#[test]
fn the_drive_to_the_dock_is_not_blamed_on_go_to_dock() {
    // The sixth cause: a level lost on the way to the dock was a step of go to dock, and reaching
    // level 0 on the way was a depletion charged to it.
    let t = trained(0);
    let (play, dock) = (t.get(PLAYING_1, 0), t.get(PLAYING_1, 1));
    let mut rng = rng();
    let mut o = OnlineEnergy::new(t, EnergyConfig::default(), online(true, 0.0), 200);
    assert_eq!(o.reading(4.3, &mut rng).unwrap().decision.action, EnergyAction::GoToDock);
    let s = o.reading(4.1, &mut rng).unwrap(); // level 0 on the way
    assert_eq!((s.decision.action, s.decision.rule), (EnergyAction::GoToDock, Some(Rule::Safety)));
    o.set_mode(Mode::Charging, &mut rng);
    o.reading(4.3, &mut rng);
    assert_eq!(o.updates(), 0, "no step ends on the way, nor at arrival");
    o.reading(4.5, &mut rng);
    o.reading(4.7, &mut rng);
    // Docked and charged two levels above where it was decided: one dock step, reward -100.
    assert_eq!((o.updates(), o.episodes()), (1, 200), "no depletion");
    assert_eq!(o.table().get(PLAYING_1, 0), play);
    let q3 = o.table().max(state_index(Mode::Charging, 3));
    assert_eq!(o.table().get(PLAYING_1, 1), dock + 0.1 * (-100.0 + 0.9 * q3 - dock));
}

/// A linear discharge while playing, one reading a second: `rate` V/s.
fn discharge(o: &mut OnlineEnergy, c: &mut Clock, from: f64, to: f64, rate: f64, rng: &mut Xoshiro256PlusPlus) {
    let mut v = from;
    while v > to {
        c.read(o, v, rng);
        v -= rate;
    }
}

#[test]
fn an_online_step_is_a_simulated_step() {
    // The step is drain_probability (0.2) x the time a level lasts playing: 5 steps a level on
    // average, as simulated, so the depletion penalty is of the simulation's size (the old
    // online step, a level, made it 5 times smaller).
    let mut rng = rng();
    let mut o = blank(online(true, 0.0));
    let mut c = Clock(0.0);
    let mut per_level = vec![];
    let mut v = 5.39;
    let mut last = (6, 0);
    while o.status().level != Some(0) {
        c.read(&mut o, v, &mut rng);
        let level = o.status().level.unwrap();
        if level != last.0 {
            per_level.push(o.steps_since_dock() - last.1);
            last = (level, o.steps_since_dock());
        }
        v -= 0.001; // a level lasts 200 s
    }
    let step = o.step_seconds().expect("measured");
    assert!((step - 40.0).abs() < 0.5, "{step}");
    // Levels 6 and 5: not measured yet, a step a level; then 5 a level.
    assert_eq!(per_level[..2], [1, 1]);
    assert!(per_level[2..].iter().all(|n| (4..=6).contains(n)), "{per_level:?}");
    assert!(o.steps_since_dock() >= 20, "{}", o.steps_since_dock());
}

#[test]
fn time_spent_at_level_0_counts_against_the_robot() {
    // The fifth cause: time spent flat was never penalised. Two robots deplete alike; one is back
    // at the dock at once, the other after 10 steps' time at level 0.
    let run = |flat_steps: f64| {
        let mut rng = rng();
        let mut o = blank(online(true, 0.0));
        let mut c = Clock(0.0);
        discharge(&mut o, &mut c, 5.39, 4.15, 0.001, &mut rng);
        let (steps, step) = (o.steps_since_dock(), o.step_seconds().unwrap());
        let end = c.0 + flat_steps * step;
        while c.0 < end {
            c.read(&mut o, 4.1, &mut rng);
        }
        let before = o.table().get(PLAYING_1, 0);
        o.set_mode(Mode::Charging, &mut rng);
        assert_eq!(o.steps_since_dock(), 0);
        (steps, o.table().get(PLAYING_1, 0) - before, o.episodes())
    };
    let (steps, at_once, episodes) = run(0.0);
    let (steps_late, late, _) = run(10.0);
    assert_eq!((steps, episodes), (steps_late, 1));
    // -0.1 * 100 x steps, the 10 steps at level 0 included.
    assert!((late - at_once + 100.0).abs() < 10.0 + 1e-9, "{at_once} {late}");
    assert!(late < at_once - 90.0);
}

#[test]
fn a_stay_at_full_lasts_a_step() {
    let mut t = trained(0);
    t.set(state_index(Mode::Charging, 6), 1, 1000.0);
    let mut rng = rng();
    let mut o = OnlineEnergy::new(t, EnergyConfig::default(), online(true, 0.0), 200);
    let mut c = Clock(0.0);
    // Measure a step (40 s), then dock at full.
    discharge(&mut o, &mut c, 5.39, 4.61, 0.001, &mut rng);
    o.set_frozen(true);
    o.set_frozen(false);
    o.set_mode(Mode::Charging, &mut rng);
    c.read(&mut o, 5.3, &mut rng);
    assert_eq!(o.decision().unwrap().action, EnergyAction::GoToDock);
    let (n, step) = (o.updates(), o.step_seconds().unwrap());
    let mut waited = 0;
    while o.updates() == n {
        c.read(&mut o, 5.3, &mut rng);
        waited += 1;
    }
    assert_eq!(o.updates(), n + 1);
    assert!(
        (f64::from(waited) - step).abs() <= 1.0,
        "a stay at full is learned after a step's time ({step} s): {waited}"
    );
}

#[test]
fn the_clock_going_back_ends_no_step() {
    let mut rng = rng();
    let mut o = blank(online(true, 0.0));
    let mut c = Clock(1000.0);
    discharge(&mut o, &mut c, 5.39, 4.71, 0.001, &mut rng);
    let n = o.updates();
    o.reading_at(4.65, RosTime::from_secs(10.0), &mut rng);
    assert_eq!(o.updates(), n, "no step spans the jump back");
    assert!(o.reading_at(4.65, RosTime::from_secs(f64::NAN), &mut rng).is_none());
}

#[test]
fn a_robot_waiting_to_leave_the_dock_at_level_0_is_kept_there() {
    let mut rng = rng();
    let mut o = OnlineEnergy::new(trained(0), EnergyConfig::default(), online(true, 0.0), 200);
    o.set_mode(Mode::Charging, &mut rng);
    assert_eq!(o.reading(5.3, &mut rng).unwrap().decision.action, EnergyAction::Play);
    // Not off the dock yet (the mode is still charging), and the battery reads level 0.
    let s = o.reading(4.1, &mut rng).unwrap();
    assert_eq!((s.decision.action, s.decision.rule), (EnergyAction::GoToDock, Some(Rule::Safety)));
}

#[test]
fn a_decision_reads_the_row_of_the_level_it_reports_regression() {
    // With hysteresis the tracker's level can stay above the one the voltage alone maps to: at
    // 4.39 V (level 1 by the map, within 0.02 V of the 4.4 V boundary) the level is still 2. The
    // decision used to take its action and Q-values from level 1's row while reporting level 2
    // (seen in ros_nodes: "level 2 (4.39 V) ... Q(go_to_dock) 650.9 > Q(play) -182.5").
    let cfg =
        OnlineConfig { learn_online: false, online_epsilon: 0.0, voltage_smoothing: 1.0, voltage_hysteresis: 0.02 };
    let t = trained(0);
    let mut o = OnlineEnergy::new(t.clone(), EnergyConfig::default(), cfg, 200);
    let mut rng = rng();
    let mut clock = 0.0;
    for v in [5.3, 5.1, 4.9, 4.7, 4.5, 4.41, 4.39] {
        clock += 1.0;
        let _ = o.reading_at(v, RosTime::from_secs(clock), &mut rng);
        if let Some(d) = o.decision() {
            let s = state_index(d.mode, d.level);
            assert_eq!((d.q_play, d.q_dock), (t.get(s, 0), t.get(s, 1)), "at {v} V: {d:?}");
            assert_eq!(d.action, EnergyAction::from_index(t.greedy(s)), "at {v} V: {d:?}");
        }
    }
    assert_eq!(o.decision().map(|d| d.level), Some(2), "hysteresis holds level 2 at 4.39 V");
}
