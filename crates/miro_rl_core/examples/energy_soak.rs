//! Prints the figures of docs/energy-online.md: the energy level learning online on the core's
//! simulated battery ([`miro_rl_core::energy::soak`]), seeds x simulated hours, against the
//! threshold the same seed trains in simulation. Simulated time: it runs in about a second.
//!
//!   cargo run -p miro_rl_core --example energy_soak [-- SEEDS HOURS [RESTART_HOURS [DRIVE_SECONDS]]]
//!
//! RESTART_HOURS 0: no restarts. DRIVE_SECONDS: battery seconds the drive to the dock takes (120).

use miro_rl_core::energy::soak::{soak, LinearBattery, SoakConfig};
use miro_rl_core::energy::{self, EnergyConfig, OnlineConfig, OnlineEnergy};
use miro_rl_core::time::RosTime;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

fn main() {
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .map(|a| a.parse().expect("numbers: SEEDS HOURS [RESTART_HOURS [DRIVE_SECONDS]]"))
        .collect();
    let seeds = args.first().copied().unwrap_or(5.0) as u64;
    let hours = args.get(1).copied().unwrap_or(100.0);
    let restart_every = args.get(2).filter(|h| **h > 0.0).map(|h| h * 3600.0);
    let d = SoakConfig::default();
    let soak_cfg =
        SoakConfig { hours, restart_every, drive_seconds: args.get(3).copied().unwrap_or(d.drive_seconds), ..d };
    let online = OnlineConfig { learn_online: true, ..OnlineConfig::default() };
    println!("{soak_cfg:?}\n{online:?}\n{:?}", LinearBattery::default());
    println!(
        "{:>4} {:>7} {:>5} {:>6} {:>8} {:>7} {:>6} {:>7} {:>9} {:>9} {:>6} {:>8}",
        "seed",
        "flat_s",
        "flats",
        "lowest",
        "play_h",
        "visits",
        "h/chg",
        "safety",
        "threshold",
        "sim_thr",
        "step_s",
        "updates"
    );
    let mut flat_total = 0.0;
    let mut within = 0;
    for seed in 0..seeds {
        let cfg = EnergyConfig::default();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let trained = energy::train(&cfg, &mut rng).table;
        let sim = energy::threshold_level(&trained);
        let mut o = OnlineEnergy::new(trained, cfg, online.clone(), 200);
        let r = soak(&mut o, &mut LinearBattery::default(), &soak_cfg, RosTime::from_secs(1_000.0), &mut rng);
        flat_total += r.flat_seconds;
        within += usize::from(matches!((r.threshold, sim), (Some(a), Some(b)) if a.abs_diff(b) <= 1));
        let lvl = |l: Option<u8>| l.map_or("none".to_string(), |l| l.to_string());
        println!(
            "{seed:>4} {:>7.0} {:>5} {:>6.3} {:>8.1} {:>7} {:>6.2} {:>7} {:>9} {:>9} {:>6.0} {:>8}",
            r.flat_seconds,
            r.flat_events,
            r.lowest_charge,
            r.play_seconds / 3600.0,
            r.dock_visits,
            r.play_hours_per_charge(),
            r.safety_takeovers,
            lvl(r.threshold),
            lvl(sim),
            r.step_seconds.unwrap_or(f64::NAN),
            r.updates,
        );
        println!("     went to dock at levels {:?}, left it at {:?}", r.went_to_dock_at, r.left_dock_at);
    }
    println!(
        "total flat: {flat_total:.0} s over {seeds} seeds x {hours} h; threshold within one level: {within}/{seeds}"
    );
}
