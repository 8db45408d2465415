//! Hostile input, by machine, for table files: damaged and random text is refused or loads
//! whole, and a table the loader accepts (however large its finite values) stays finite while
//! the engagement level learns on it with the largest rewards a config allows.
//!
//! (The config sections are fuzzed where they are loaded from files: miro_rl_store's
//! `tests/hostile_configs.rs`, which covers every crate's sections.)
//!
//! Budget: fixed case counts per test and a fixed seed (`miro_testkit::proptest_config`), no
//! failure files. The other hostile suites: `hostile_energy.rs`, `hostile_tables.rs`,
//! `hostile_engagement.rs`.

use miro_rl_core::energy::{self, EnergyConfig, LEVELS};
use miro_rl_core::engagement::{self, EngagementConfig, EngagementLearner, Input};
use miro_rl_core::table_file::{TableError, TableFile};
use miro_rl_core::time::RosTime;
use miro_rl_core::QTable;
use proptest::prelude::*;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

/// The suites' fixed seed (`miro_testkit::proptest_config`: the same cases every run).
const SEED: u64 = 0x6d69_726f_5f72_6c01;

fn config(cases: u32) -> proptest::test_runner::Config {
    miro_testkit::proptest_config(cases, SEED)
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
        let mut t = RosTime::from_secs(0.0);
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
