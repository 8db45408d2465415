//! Hostile input, by machine, for the energy level: the online learner fed any sequence of
//! readings (absurd voltages, NaN), modes and staleness, and training from any valid config.
//! Whatever arrives: no panic, the table and the tracked voltage stay finite, and a refused
//! reading changes nothing.
//!
//! Budget: fixed case counts per test and a fixed seed (`miro_testkit::proptest_config`), no
//! failure files. The other hostile suites: `hostile_energy.rs`, `hostile_tables.rs`,
//! `hostile_engagement.rs`.

use miro_rl_core::energy::{self, EnergyConfig, Mode, OnlineConfig, OnlineEnergy, LEVELS};
use miro_rl_core::QTable;
use proptest::prelude::*;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

/// The suites' fixed seed (`miro_testkit::proptest_config`: the same cases every run).
const SEED: u64 = 0x6d69_726f_5f72_6c01;

fn config(cases: u32) -> proptest::test_runner::Config {
    miro_testkit::proptest_config(cases, SEED)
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
