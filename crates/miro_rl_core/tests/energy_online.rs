//! Online energy learning on a simulated battery (issue 14 item 1): a robot learning online never
//! runs flat, and still learns (its threshold stays within a level of the one trained in
//! simulation). Seeded; the soak itself is `miro_rl_core::energy::soak`.

use miro_rl_core::energy::soak::{soak, LinearBattery, SoakConfig, SoakReport};
use miro_rl_core::energy::{self, EnergyConfig, OnlineConfig, OnlineEnergy};
use miro_rl_core::time::RosTime;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

fn run(seed: u64, hours: f64, online: OnlineConfig) -> (SoakReport, Option<u8>) {
    let cfg = EnergyConfig::default();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let trained = energy::train(&cfg, &mut rng).table;
    let sim_threshold = energy::threshold_level(&trained);
    let mut o = OnlineEnergy::new(trained, cfg, online, 200);
    let mut battery = LinearBattery::default();
    let soak_cfg = SoakConfig { hours, ..Default::default() };
    let r = soak(&mut o, &mut battery, &soak_cfg, RosTime::from_secs(1_000.0), &mut rng);
    (r, sim_threshold)
}

fn learning() -> OnlineConfig {
    OnlineConfig { learn_online: true, ..OnlineConfig::default() }
}

#[test]
fn learning_online_never_runs_flat_and_keeps_the_threshold() {
    for seed in 0..5 {
        let (r, sim) = run(seed, 100.0, learning());
        println!("seed {seed}: {r:?}, trained threshold {sim:?}");
        assert_eq!(r.flat_seconds, 0.0, "seed {seed}: flat {} s ({r:?})", r.flat_seconds);
        let (learned, sim) = (r.threshold.expect("a threshold"), sim.expect("a trained threshold"));
        assert!(learned.abs_diff(sim) <= 1, "seed {seed}: learned {learned}, trained {sim}");
        assert!(r.play_hours_per_charge() > 1.0, "seed {seed}: {r:?}");
    }
}

#[test]
fn the_frozen_table_never_runs_flat() {
    let (r, _) = run(0, 100.0, OnlineConfig::default());
    assert_eq!(r.flat_seconds, 0.0, "{r:?}");
}
