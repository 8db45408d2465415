//! Hostile input, by machine: person ids, table files, and the two learners fed any sequence of
//! inputs (NaN and infinite times, time going backwards, unknown and malformed person ids,
//! absurd voltages). Whatever arrives: no panic, a clear error, tables stay finite, and a
//! refused input changes nothing (the learner is exactly as if it had not come).
//!
//! (The config sections are fuzzed where they are loaded from files: miro_rl_store's
//! `tests/hostile_configs.rs`, which covers every crate's sections.)
//!
//! Budget: fixed case counts per test and a fixed seed (see `config()`), no failure files.

use miro_rl_core::energy::{self, EnergyConfig, Mode, OnlineConfig, OnlineEnergy, LEVELS};
use miro_rl_core::engagement::{
    self, validate_person_id, EngagementConfig, EngagementLearner, Event, Input, PersonIdError, UnknownPerson, GUEST,
};
use miro_rl_core::table_file::{TableError, TableFile};
use miro_rl_core::QTable;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

/// A fixed seed, so CI runs the same cases every time; `PROPTEST_RNG_SEED` / `PROPTEST_CASES`
/// override it for a longer hunt. No failure persistence: a found case becomes a named test.
fn config(cases: u32) -> Config {
    let mut c = Config { cases, failure_persistence: None, ..Config::default() };
    if std::env::var_os("PROPTEST_RNG_SEED").is_none() {
        c.rng_seed = RngSeed::Fixed(0x6d69_726f_5f72_6c01);
    }
    if let Some(n) = std::env::var("PROPTEST_CASES").ok().and_then(|s| s.parse().ok()) {
        c.cases = n;
    }
    c
}

/// The id rule, written out independently of `validate_person_id`.
fn id_is_valid(id: &str) -> bool {
    !id.is_empty()
        && id.len() <= 64
        && id.bytes().all(|b| b.is_ascii_alphanumeric() || b"-_.".contains(&b))
        && !id.starts_with(['_', '.'])
}

/// Ids of every sort: valid ones, near-valid ones (one bad character, too long, reserved),
/// unicode, control characters, path tricks.
fn any_id() -> impl Strategy<Value = String> {
    prop_oneof![
        3 => "[a-zA-Z0-9][a-zA-Z0-9._-]{0,12}",
        1 => "[a-z]{1,8}[ /\\\\:*?\"<>|\u{0}\u{7f}\u{e9}\u{202e}\n][a-z]{0,4}",
        1 => "[a-z]{60,70}",
        1 => "[_.][a-z]{0,6}",
        1 => Just(GUEST.to_string()),
        1 => prop_oneof![Just(String::new()), Just("..".into()), Just("../x".into()), Just("a/../../b".into())],
        1 => "\\PC{0,10}",
        1 => any::<Vec<char>>().prop_map(|v| v.into_iter().take(20).collect()),
    ]
}

proptest! {
    #![proptest_config(config(2000))]

    #[test]
    fn person_ids_are_accepted_exactly_by_the_rule(id in any_id()) {
        let r = validate_person_id(&id);
        prop_assert_eq!(r.is_ok(), id_is_valid(&id), "{:?} -> {:?}", id, r);
        if let Err(e) = r {
            prop_assert!(!e.to_string().is_empty());
            if let PersonIdError::BadCharacter(c) = e {
                prop_assert!(id.contains(c));
            }
        }
    }
}

/// A time step: mostly forward, sometimes backwards, a long gap, or no time at all.
fn time_step() -> impl Strategy<Value = TimeStep> {
    prop_oneof![
        8 => (0.0..2.0f64).prop_map(TimeStep::Forward),
        1 => (-5.0..0.0f64).prop_map(TimeStep::Forward),
        1 => (0.0..1e4f64).prop_map(TimeStep::Forward),
        1 => prop_oneof![Just(f64::NAN), Just(f64::INFINITY), Just(f64::NEG_INFINITY), Just(1e300), Just(-1e300)]
            .prop_map(TimeStep::Absurd),
    ]
}

#[derive(Debug, Clone, Copy)]
enum TimeStep {
    /// The clock moves by this much.
    Forward(f64),
    /// This one input comes at this time; the clock does not move.
    Absurd(f64),
}

fn engagement_input() -> impl Strategy<Value = Input> {
    let known = prop_oneof![Just("alice".to_string()), Just("bob".to_string())];
    prop_oneof![
        3 => known.clone().prop_map(Input::PersonSeen),
        2 => any_id().prop_map(Input::PersonSeen),
        1 => known.prop_map(Input::PersonLost),
        1 => any_id().prop_map(Input::PersonLost),
        3 => Just(Input::HeadPat),
        1 => Just(Input::BodyPat),
        1 => Just(Input::EndSignal),
        1 => Just(Input::Pause),
        1 => Just(Input::Resume),
        2 => Just(Input::Tick),
    ]
}

fn engagement_config() -> impl Strategy<Value = EngagementConfig> {
    (
        prop_oneof![Just(UnknownPerson::Guest), Just(UnknownPerson::Ignore), Just(UnknownPerson::Register)],
        any::<bool>(),
        prop_oneof![Just(10.0), Just(1e6), Just(-1e6)],
        prop_oneof![Just(0.9), Just(1.0), Just(0.0)],
    )
        .prop_map(|(unknown_person, learn_unrewarded_steps, head_pat_reward, discount)| EngagementConfig {
            unknown_person,
            learn_unrewarded_steps,
            head_pat_reward,
            discount,
            persons: vec!["alice".into(), "bob".into()],
            ..EngagementConfig::default()
        })
}

/// The learner's whole state, for "nothing changed" comparisons.
fn snapshot(l: &EngagementLearner) -> String {
    format!("{l:?}")
}

proptest! {
    #![proptest_config(config(300))]

    #[test]
    fn the_engagement_learner_takes_anything(
        cfg in engagement_config(),
        seq in prop::collection::vec((time_step(), engagement_input(), any::<bool>()), 1..120),
        seed in any::<u64>(),
    ) {
        let mut learner = EngagementLearner::new(cfg.clone());
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let mut now = 0.0;
        let mut events = Vec::new();
        for (step, input, frozen_flip) in seq {
            if frozen_flip && matches!(input, Input::Tick) {
                learner.set_frozen(!learner.is_frozen());
            }
            let t = match step {
                TimeStep::Forward(dt) => {
                    now += dt;
                    now
                }
                TimeStep::Absurd(t) => t,
            };
            // A refused input (a non-finite time; an id that is not a person id, unless it is
            // the recogniser's `_guest`) must leave the learner exactly as a Tick at that time
            // would, or (non-finite time) exactly as it was.
            let refused_id = match &input {
                Input::PersonSeen(id) | Input::PersonLost(id) => id != GUEST && validate_person_id(id).is_err(),
                _ => false,
            };
            let before = snapshot(&learner);
            let mut twin = learner.clone();
            let mut twin_rng = rng.clone();
            let mut twin_events = Vec::new();
            let start = events.len();
            learner.handle(input.clone(), t, &mut rng, &mut events);
            if !t.is_finite() {
                prop_assert_eq!(snapshot(&learner), before, "{:?} at t = {} changed the learner", input, t);
                prop_assert!(events.len() == start, "{:?} at t = {} made events {:?}", input, t, &events[start..]);
            } else if refused_id {
                twin.handle(Input::Tick, t, &mut twin_rng, &mut twin_events);
                prop_assert_eq!(snapshot(&learner), snapshot(&twin), "{:?} was not refused", input);
                prop_assert_eq!(&events[start..], &twin_events[..]);
            }
            for (id, m) in learner.models() {
                prop_assert!(id == GUEST || validate_person_id(id).is_ok(), "a table for {:?}", id);
                prop_assert!(m.table.is_finite(), "{}'s table is not finite: {:?}", id, m.table);
                prop_assert!(
                    m.temperature.is_finite() && m.temperature >= cfg.min_temperature,
                    "{}'s temperature {}", id, m.temperature
                );
                if cfg.unknown_person != UnknownPerson::Register {
                    prop_assert!(id == GUEST || cfg.persons.contains(id), "a table for unregistered {:?}", id);
                }
            }
            if cfg.unknown_person != UnknownPerson::Guest {
                prop_assert!(learner.model(GUEST).is_none());
            }
            if let Some(d) = learner.deadline() {
                prop_assert!(d.is_finite(), "deadline {}", d);
            }
            for e in &events[start..] {
                match e {
                    Event::ActionChosen { probabilities, temperature, .. } => {
                        let sum: f64 = probabilities.iter().sum();
                        prop_assert!((sum - 1.0).abs() < 1e-9 && probabilities.iter().all(|p| p.is_finite() && *p >= 0.0));
                        prop_assert!(temperature.is_finite());
                    }
                    Event::StepEnded { q, reward, .. } => prop_assert!(q.is_finite() && reward.is_finite()),
                    Event::EpisodeEnded { total_reward, .. } => prop_assert!(total_reward.is_finite()),
                    _ => {}
                }
            }
        }
    }
}

/// Voltages of every sort: a battery's, just outside, absurd, not a number.
fn voltage() -> impl Strategy<Value = f64> {
    prop_oneof![
        6 => 3.5..6.0f64,
        1 => -1e3..1e3f64,
        1 => prop_oneof![Just(f64::NAN), Just(f64::INFINITY), Just(f64::NEG_INFINITY), Just(1e308), Just(-1e308), Just(f64::MIN_POSITIVE)],
    ]
}

#[derive(Debug, Clone)]
enum EnergyInput {
    Reading(f64),
    Mode(Mode),
    Frozen(bool),
    Stale(bool),
}

fn energy_input() -> impl Strategy<Value = EnergyInput> {
    prop_oneof![
        8 => voltage().prop_map(EnergyInput::Reading),
        2 => prop_oneof![Just(Mode::Playing), Just(Mode::Charging)].prop_map(EnergyInput::Mode),
        1 => any::<bool>().prop_map(EnergyInput::Frozen),
        1 => any::<bool>().prop_map(EnergyInput::Stale),
    ]
}

proptest! {
    #![proptest_config(config(300))]

    #[test]
    fn the_energy_level_takes_any_readings(
        seq in prop::collection::vec(energy_input(), 1..150),
        learn_online in any::<bool>(),
        epsilon in 0.0..=1.0f64,
        smoothing in prop_oneof![Just(1.0), Just(0.2), 0.01..=1.0f64],
        seed in any::<u64>(),
    ) {
        let online = OnlineConfig { learn_online, online_epsilon: epsilon, voltage_smoothing: smoothing, ..OnlineConfig::default() };
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let table = energy::train(&EnergyConfig::default(), &mut rng).table;
        let mut o = OnlineEnergy::new(table, EnergyConfig::default(), online, 200);
        for input in seq {
            match input {
                EnergyInput::Reading(v) => {
                    let (table, updates, episodes) = (o.table().clone(), o.updates(), o.episodes());
                    let step = o.reading(v, &mut rng);
                    if !v.is_finite() {
                        // Refused: no step, nothing learned, nothing tracked.
                        prop_assert!(step.is_none(), "a reading of {} made a step", v);
                        prop_assert_eq!(o.table(), &table);
                        prop_assert_eq!((o.updates(), o.episodes()), (updates, episodes));
                    }
                    if let Some(s) = step {
                        prop_assert!((s.decision.level as usize) < LEVELS);
                        prop_assert!(!s.reason.is_empty());
                    }
                }
                EnergyInput::Mode(m) => {
                    o.set_mode(m, &mut rng);
                }
                EnergyInput::Frozen(f) => o.set_frozen(f),
                EnergyInput::Stale(s) => {
                    o.set_stale(s, &mut rng);
                }
            }
            prop_assert!(o.table().is_finite(), "the table is not finite: {:?}", o.table());
            let st = o.status();
            if let Some(v) = st.voltage {
                prop_assert!(v.is_finite(), "the tracked voltage is {}", v);
            }
            prop_assert!(st.q_play.iter().chain(&st.q_dock).all(|q| q.is_finite()));
        }
    }
}

fn engagement_file() -> TableFile {
    let cfg = EngagementConfig::default();
    let mut q = QTable::new(engagement::N_STATES, engagement::N_ACTIONS);
    q.set(1, 2, 3.25);
    q.set(3, 0, -0.1);
    let mut m = engagement::PersonModel::new(&cfg);
    m.table = q;
    m.episodes = 4;
    m.steps = 31;
    m.table_file("alice", &cfg)
}

fn energy_file() -> TableFile {
    let mut q = QTable::new(2 * LEVELS, 2);
    q.set(3, 1, 0.1 + 0.2);
    energy::table_file(&EnergyConfig::default(), &q, 200, 0.05, 7)
}

#[derive(Debug, Clone)]
enum TextDamage {
    Truncate(prop::sample::Index),
    FlipBit(prop::sample::Index, u8),
    Insert(prop::sample::Index, String),
    DuplicateLine(prop::sample::Index),
    DeleteLine(prop::sample::Index),
    /// A number on a line replaced (NaN, infinite, huge, negative, a word).
    Number(prop::sample::Index, &'static str),
}

fn text_damage() -> impl Strategy<Value = TextDamage> {
    let idx = any::<prop::sample::Index>;
    prop_oneof![
        idx().prop_map(TextDamage::Truncate),
        (idx(), 0u8..7).prop_map(|(i, b)| TextDamage::FlipBit(i, b)),
        (idx(), "[\\PC\n:\\-\\[\\]{}]{1,6}").prop_map(|(i, s)| TextDamage::Insert(i, s)),
        idx().prop_map(TextDamage::DuplicateLine),
        idx().prop_map(TextDamage::DeleteLine),
        (
            idx(),
            prop::sample::select(vec![
                ".nan",
                ".inf",
                "-.inf",
                "1e999",
                "-1",
                "1e308",
                "x",
                "~",
                "[]",
                "99999999999999999999"
            ])
        )
            .prop_map(|(i, s)| TextDamage::Number(i, s)),
    ]
}

/// `None` when the damage is not possible (no number to replace) or gives no valid UTF-8.
fn damage(text: &str, d: &TextDamage) -> Option<String> {
    let lines: Vec<&str> = text.lines().collect();
    let joined = |ls: Vec<String>| ls.join("\n") + "\n";
    Some(match d {
        TextDamage::Truncate(i) => text[..i.index(text.len() + 1)].to_string(),
        TextDamage::FlipBit(i, b) => {
            let mut bytes = text.as_bytes().to_vec();
            let j = i.index(bytes.len());
            bytes[j] ^= 1 << b; // bit 7 is never flipped: the text stays ASCII
            String::from_utf8(bytes).ok()?
        }
        TextDamage::Insert(i, s) => {
            let j = i.index(text.len() + 1);
            format!("{}{s}{}", &text[..j], &text[j..])
        }
        TextDamage::DuplicateLine(i) => {
            let j = i.index(lines.len());
            let mut ls: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
            ls.insert(j, lines[j].to_string());
            joined(ls)
        }
        TextDamage::DeleteLine(i) => {
            let j = i.index(lines.len());
            let mut ls: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
            ls.remove(j);
            joined(ls)
        }
        TextDamage::Number(i, s) => {
            let numbered: Vec<usize> =
                (0..lines.len()).filter(|&k| lines[k].trim_end().ends_with(|c: char| c.is_ascii_digit())).collect();
            if numbered.is_empty() {
                return None;
            }
            let k = *i.get(&numbered);
            let line = lines[k].trim_end();
            let cut = line.rfind([' ', '-']).map_or(0, |p| p + 1);
            let mut ls: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
            ls[k] = format!("{}{s}", &line[..cut]);
            joined(ls)
        }
    })
}

/// A table that loads is whole: the right shape, finite values; its kind and labels are what
/// they claim, and it reloads to itself.
fn check_table_text(text: &str, good: &TableFile) -> Result<(), TestCaseError> {
    match TableFile::from_yaml(text) {
        Ok(f) => {
            prop_assert!(!f.states.is_empty() && !f.actions.is_empty());
            prop_assert_eq!(f.q.len(), f.states.len());
            prop_assert!(f.q.iter().all(|r| r.len() == f.actions.len() && r.iter().all(|v| v.is_finite())));
            if let Some(t) = f.temperature {
                prop_assert!(t.is_finite() && t > 0.0);
            }
            let again = TableFile::from_yaml(&f.to_yaml());
            prop_assert_eq!(again.as_ref(), Ok(&f));
            let t = f.table(good.kind, &good.states, &good.actions);
            if f.kind == good.kind && f.states == good.states && f.actions == good.actions {
                let t = t.expect("kind and labels match");
                prop_assert!(t.is_finite() && t.n_states() == good.states.len());
            } else {
                prop_assert!(matches!(t, Err(TableError::Mismatch { .. })), "{:?}", t);
            }
        }
        Err(e) => prop_assert!(!e.to_string().is_empty()),
    }
    Ok(())
}

proptest! {
    #![proptest_config(config(1000))]

    #[test]
    fn damaged_table_files_are_refused_or_whole(d in text_damage(), engagement in any::<bool>()) {
        let good = if engagement { engagement_file() } else { energy_file() };
        if let Some(text) = damage(&good.to_yaml(), &d) {
            check_table_text(&text, &good)?;
        }
    }

    #[test]
    fn random_text_is_never_a_table(text in "\\PC{0,300}", bytes in prop::collection::vec(any::<u8>(), 0..300)) {
        prop_assert!(TableFile::from_yaml(&text).is_err());
        prop_assert!(TableFile::from_yaml(&String::from_utf8_lossy(&bytes)).is_err());
    }
}

#[test]
fn a_nan_time_changes_nothing_regression() {
    // Found by the_engagement_learner_takes_anything: an episode started at a NaN time never
    // timed out and its action never ended (the learner stayed wedged until the person left).
    let cfg = EngagementConfig { persons: vec!["alice".into()], ..EngagementConfig::default() };
    let mut l = EngagementLearner::new(cfg);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    let mut ev = Vec::new();
    l.handle(Input::PersonSeen("alice".into()), f64::NAN, &mut rng, &mut ev);
    assert!(ev.is_empty() && l.episode().is_none(), "{ev:?}");
    l.handle(Input::PersonSeen("alice".into()), 1.0, &mut rng, &mut ev);
    assert!(matches!(ev[0], Event::EpisodeStarted { .. }));
    let before = format!("{l:?}");
    for t in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        l.handle(Input::HeadPat, t, &mut rng, &mut ev);
        l.handle(Input::Tick, t, &mut rng, &mut ev);
    }
    assert_eq!(format!("{l:?}"), before);
    assert_eq!(l.deadline(), Some(2.0));
}

#[test]
fn a_nan_voltage_is_not_learned_regression() {
    // Found by the_energy_level_takes_any_readings: a NaN reading made the filtered voltage NaN
    // for good, which reads as level 0 (depleted): learning online, it was learned as a depletion.
    let online = OnlineConfig { learn_online: true, online_epsilon: 0.0, voltage_smoothing: 0.2, ..Default::default() };
    let mut o = OnlineEnergy::new(QTable::new(2 * LEVELS, 2), EnergyConfig::default(), online, 0);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    o.reading(5.3, &mut rng).unwrap();
    for v in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        assert!(o.reading(v, &mut rng).is_none());
    }
    assert_eq!(o.status().voltage, Some(5.3));
    assert_eq!((o.updates(), o.episodes()), (0, 0));
    // Finite but absurd readings either way cannot overflow the filter into NaN either.
    o.reading(1e308, &mut rng);
    o.reading(-1e308, &mut rng);
    assert!(o.status().voltage.is_some_and(f64::is_finite));
}

#[test]
fn a_nan_hyperparameter_is_refused_regression() {
    // Found by damaged_table_files_are_refused_or_whole: a table whose recorded hyper-parameters
    // held a NaN was accepted (and did not even equal itself when saved again).
    let text = energy_file().to_yaml().replacen("discount: 0.9", "discount: .nan", 1);
    assert!(text.contains(".nan"));
    assert!(matches!(TableFile::from_yaml(&text), Err(TableError::Shape(m)) if m.contains("discount")));
}

proptest! {
    #![proptest_config(config(200))]

    #[test]
    fn any_valid_energy_config_trains_a_finite_table(
        play in prop_oneof![Just(100.0), -1e300..1e300f64, Just(f64::MAX), Just(-f64::MAX)],
        dock in prop_oneof![Just(-100.0), -1e300..1e300f64, Just(f64::MAX)],
        penalty in prop_oneof![Just(100.0), 0.0..1e300f64, Just(f64::MAX)],
        discount in prop_oneof![Just(0.9), Just(1.0), 0.0..=1.0f64],
        learning_rate in prop_oneof![Just(0.1), Just(1.0), 1e-9..=1.0f64],
        seed in any::<u64>(),
    ) {
        use miro_rl_core::config::Validate;
        let mut cfg = EnergyConfig::default();
        cfg.environment.play_reward = play;
        cfg.environment.dock_reward = dock;
        cfg.environment.depletion_penalty_per_step = penalty;
        cfg.learning.discount = discount;
        cfg.learning.learning_rate = learning_rate;
        cfg.learning.episodes = 20;
        cfg.learning.max_steps = 200;
        if cfg.validate("energy").is_ok() {
            let t = energy::train(&cfg, &mut Xoshiro256PlusPlus::seed_from_u64(seed)).table;
            prop_assert!(t.is_finite(), "a valid config trained a table that is not finite: {:?}\n{:?}", cfg, t);
        }
    }
}

proptest! {
    #![proptest_config(config(200))]

    #[test]
    fn any_table_the_loader_accepts_stays_finite_while_learning(
        values in prop::collection::vec(prop_oneof![3 => -1e3..1e3f64, 1 => -f64::MAX..f64::MAX, 1 => prop_oneof![Just(f64::MAX), Just(-f64::MAX), Just(1e308), Just(-1e308)]], 12),
        pats in prop::collection::vec(any::<bool>(), 1..60),
        seed in any::<u64>(),
    ) {
        // A table file that loads (finite values, however large), then the largest rewards a valid
        // config allows and the largest discount: learning never leaves the finite numbers.
        let mut good = engagement_file();
        good.q = values.chunks(engagement::N_ACTIONS).map(<[f64]>::to_vec).collect();
        let Ok(f) = TableFile::from_yaml(&good.to_yaml()) else { return Ok(()) };
        let table = f.table(f.kind, &engagement::state_labels(), &engagement::action_labels()).unwrap();
        let cfg = EngagementConfig {
            persons: vec!["alice".into()],
            head_pat_reward: 1e6,
            discount: 1.0,
            learning_rate: 1.0,
            learn_unrewarded_steps: true,
            ..EngagementConfig::default()
        };
        let mut l = EngagementLearner::new(cfg.clone());
        l.insert_model("alice", engagement::PersonModel::from_table_file(&f, table, &cfg)).unwrap();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let mut ev = Vec::new();
        let mut t = 0.0;
        for pat in pats {
            t += 0.5;
            l.handle(Input::PersonSeen("alice".into()), t, &mut rng, &mut ev);
            if pat {
                l.handle(Input::HeadPat, t + 0.1, &mut rng, &mut ev);
            }
            t += 6.0;
            l.handle(Input::PersonSeen("alice".into()), t, &mut rng, &mut ev);
            let m = l.model("alice").unwrap();
            prop_assert!(m.table.is_finite(), "{:?}", m.table);
        }
    }
}

#[test]
fn huge_rewards_and_q_values_are_refused_regression() {
    // Found by any_valid_energy_config_trains_a_finite_table: a reward of f64::MAX passed the
    // energy config's check (finite) and trained a table of infinities; and by
    // any_table_the_loader_accepts_stays_finite_while_learning: a table file of finite but huge
    // values (1e308) loaded, and one head pat made it infinite.
    use miro_rl_core::config::Validate;
    let mut cfg = EnergyConfig::default();
    cfg.environment.dock_reward = f64::MAX;
    assert_eq!(cfg.validate("energy").unwrap_err().key, "energy.environment.dock_reward");
    let mut cfg = EnergyConfig::default();
    cfg.environment.depletion_penalty_per_step = 1e7;
    assert_eq!(cfg.validate("energy").unwrap_err().key, "energy.environment.depletion_penalty_per_step");
    let mut f = engagement_file();
    f.q[1][1] = 1e308;
    assert!(matches!(TableFile::from_yaml(&f.to_yaml()), Err(TableError::NotFinite { value, .. }) if value == 1e308));
    f.q[1][1] = -1e15;
    assert!(TableFile::from_yaml(&f.to_yaml()).is_ok());
}
