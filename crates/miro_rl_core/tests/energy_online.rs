//! Online energy learning on the core's simulated battery (issue 14 item 1): a robot learning
//! online never runs flat, and still learns (its threshold stays within a level of the one
//! trained in simulation). Seeded, on simulated time (no clock); the soak itself is
//! `miro_rl_core::energy::soak`, and `cargo run -p miro_rl_core --example energy_soak` prints
//! its figures.

use miro_rl_core::energy::soak::{soak, LinearBattery, SoakConfig, SoakReport};
use miro_rl_core::energy::{self, state_index, EnergyAction, EnergyConfig, Mode, OnlineConfig, OnlineEnergy, Rule};
use miro_rl_core::time::RosTime;
use proptest::prelude::*;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

fn run(seed: u64, soak_cfg: &SoakConfig, online: OnlineConfig) -> (SoakReport, Option<u8>) {
    let cfg = EnergyConfig::default();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let trained = energy::train(&cfg, &mut rng).table;
    let sim_threshold = energy::threshold_level(&trained);
    let mut o = OnlineEnergy::new(trained, cfg, online, 200);
    let r = soak(&mut o, &mut LinearBattery::default(), soak_cfg, RosTime::from_secs(1_000.0), &mut rng);
    (r, sim_threshold)
}

fn learning() -> OnlineConfig {
    OnlineConfig { learn_online: true, ..OnlineConfig::default() }
}

fn check(seed: u64, r: &SoakReport, sim: Option<u8>) {
    println!("seed {seed}: {r:?}, trained threshold {sim:?}");
    assert_eq!(r.flat_seconds, 0.0, "seed {seed}: flat {} s ({r:?})", r.flat_seconds);
    let (learned, sim) = (r.threshold.expect("a threshold"), sim.expect("a trained threshold"));
    assert!(learned.abs_diff(sim) <= 1, "seed {seed}: learned {learned}, trained {sim}");
    assert!(r.updates > 100, "seed {seed}: it learned ({r:?})");
    assert!(r.play_hours_per_charge() > 3.0, "seed {seed}: {r:?}");
}

#[test]
fn learning_online_never_runs_flat_and_keeps_the_threshold() {
    for seed in 0..5 {
        let (r, sim) = run(seed, &SoakConfig::default(), learning());
        check(seed, &r, sim);
    }
}

#[test]
fn restarts_do_not_make_it_run_flat() {
    // Issue 14: restarts amplified the causes (a restart docked at a low level, the step under
    // way and the measured step time lost).
    let c = SoakConfig { restart_every: Some(2.7 * 3600.0), ..Default::default() };
    for seed in 0..5 {
        let (r, sim) = run(seed, &c, learning());
        assert!(r.restarts >= 30);
        check(seed, &r, sim);
    }
}

#[test]
fn exploring_hard_does_not_make_it_run_flat() {
    let online = OnlineConfig { online_epsilon: 0.3, ..learning() };
    for seed in 0..5 {
        let (r, _) = run(seed, &SoakConfig::default(), online.clone());
        assert_eq!(r.flat_seconds, 0.0, "seed {seed}: {r:?}");
    }
}

#[test]
fn the_frozen_table_never_runs_flat() {
    let (r, sim) = run(0, &SoakConfig::default(), OnlineConfig::default());
    assert_eq!((r.flat_seconds, r.updates, r.threshold), (0.0, 0, sim), "{r:?}");
}

#[derive(Debug, Clone)]
enum Input {
    /// A reading this many seconds after the last.
    Reading(f64, f64),
    Mode(Mode),
    Frozen(bool),
    Stale(bool),
}

fn input() -> impl Strategy<Value = Input> {
    prop_oneof![
        8 => (3.9..5.6f64, 0.0..2000.0f64).prop_map(|(v, dt)| Input::Reading(v, dt)),
        2 => prop_oneof![Just(Mode::Playing), Just(Mode::Charging)].prop_map(Input::Mode),
        1 => any::<bool>().prop_map(Input::Frozen),
        1 => any::<bool>().prop_map(Input::Stale),
    ]
}

proptest! {
    #![proptest_config(miro_testkit::proptest_config(200, 0x656e_6572_6779))]

    /// Whatever comes, every decision at level 0 is the safety rule's (go and charge), no
    /// decision of a rule is an exploration, and no row a rule decides in is ever learned.
    #[test]
    fn at_level_0_the_safety_rule_decides_and_is_never_learned(
        seq in prop::collection::vec(input(), 1..300),
        epsilon in 0.0..=1.0f64,
        seed in any::<u64>(),
    ) {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let table = energy::train(&EnergyConfig::default(), &mut rng).table;
        let before = table.clone();
        let online = OnlineConfig { learn_online: true, online_epsilon: epsilon, ..OnlineConfig::default() };
        let mut o = OnlineEnergy::new(table, EnergyConfig::default(), online, 200);
        let mut t = 0.0;
        for i in seq {
            let step = match i {
                Input::Reading(v, dt) => {
                    t += dt;
                    o.reading_at(v, RosTime::from_secs(t), &mut rng)
                }
                Input::Mode(m) => o.set_mode(m, &mut rng),
                Input::Frozen(f) => {
                    o.set_frozen(f);
                    None
                }
                Input::Stale(s) => o.set_stale(s, &mut rng),
            };
            if let Some(s) = step {
                let d = s.decision;
                if d.level == 0 {
                    prop_assert_eq!((d.action, d.rule), (EnergyAction::GoToDock, Some(Rule::Safety)), "{}", s.reason);
                }
                if d.rule.is_some() {
                    prop_assert!(!d.explored && d.action == EnergyAction::GoToDock, "{}", s.reason);
                }
            }
            prop_assert!(o.table().is_finite());
            for mode in [Mode::Playing, Mode::Charging] {
                prop_assert_eq!(o.table().row(state_index(mode, 0)), before.row(state_index(mode, 0)));
            }
        }
    }
}
