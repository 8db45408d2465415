//! `cargo bench -p miro_rl_cli --bench core`: timings of the learning core as the CLI uses it.
//! A plain program (no harness, no criterion): each figure is the median and the minimum over
//! repeated runs, printed as it is measured.

use std::hint::black_box;
use std::path::Path;
use std::time::{Duration, Instant};

use miro_rl_cli::args::default_threads;
use miro_rl_core::energy::{self, EnergyConfig};
use miro_rl_core::engagement::EngagementConfig;
use miro_rl_core::persona::{self, Persona};
use miro_rl_core::policy::softmax_into;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

const RUNS: usize = 20;

/// Median and minimum of `runs` timings of `f`, which returns a count of work items done.
fn measure(runs: usize, mut f: impl FnMut() -> u64) -> (Duration, Duration, u64) {
    // One untimed run warms caches and the allocator.
    let items = f();
    let mut times: Vec<Duration> = (0..runs)
        .map(|_| {
            let t = Instant::now();
            black_box(f());
            t.elapsed()
        })
        .collect();
    times.sort();
    (times[runs / 2], times[0], items)
}

fn micros(d: Duration) -> f64 {
    d.as_secs_f64() * 1e6
}

fn nanos_each(d: Duration, n: u64) -> f64 {
    d.as_secs_f64() * 1e9 / n as f64
}

fn main() {
    // `cargo bench` passes `--bench`; there is nothing to filter.
    println!("miro_rl_cli bench `core` ({RUNS} runs each; median / min)");

    let cfg = EnergyConfig::default();
    // A training takes about a millisecond: many runs cost little and steady the figure.
    let (median, min, updates) = measure(10 * RUNS, || {
        let t = energy::train(&cfg, &mut Xoshiro256PlusPlus::seed_from_u64(0));
        t.episodes.iter().map(|e| u64::from(e.steps)).sum()
    });
    println!(
        "energy training, 200 episodes (seed 0, {updates} Q-updates): {:.1} / {:.1} us per training, {:.2} / {:.2} ns per Q-update",
        micros(median),
        micros(min),
        nanos_each(median, updates),
        nanos_each(min, updates)
    );

    let calls: u64 = 1_000_000;
    let q = [12.5, -3.0, 40.25];
    let (median, min, _) = measure(RUNS, || {
        let mut out = [0.0; 3];
        let mut acc = 0.0;
        for i in 0..calls {
            let tau = black_box(1.0 + (i & 7) as f64);
            softmax_into(black_box(&q), tau, &mut out);
            acc += out[0];
        }
        black_box(acc);
        calls
    });
    println!(
        "softmax over 3 actions ({calls} calls a run): {:.2} / {:.2} ns per call",
        nanos_each(median, calls),
        nanos_each(min, calls)
    );

    let persona_path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config/persona_alice.yaml");
    let persona: Persona = miro_rl_store::load_config(&persona_path).expect("the shipped persona loads");
    let ecfg = EngagementConfig::default();
    let (median, min, steps) = measure(RUNS, || {
        let (_, records) = persona::simulate(&ecfg, &persona, 20, &mut Xoshiro256PlusPlus::seed_from_u64(0));
        records.iter().map(|r| u64::from(r.steps)).sum()
    });
    println!(
        "simulate-engagement, 20 episodes (persona alice, seed 0, {steps} steps): {:.1} / {:.1} us per simulation",
        micros(median),
        micros(min)
    );

    let seeds = 10_000;
    let threads = default_threads();
    let sweeps = 3;
    let mut walls = Vec::with_capacity(sweeps);
    let mut tally = None;
    for _ in 0..sweeps {
        let t = Instant::now();
        let this = miro_rl_cli::sweep(&cfg, 0, seeds, threads, None);
        walls.push(t.elapsed());
        if let Some(previous) = tally {
            assert_eq!(previous, this, "a sweep's tally depends only on its seeds");
        }
        tally = Some(this);
    }
    let tally = tally.expect("at least one sweep");
    walls.sort();
    let (median, min) = (walls[sweeps / 2], walls[0]);
    println!(
        "sweep-energy, {seeds} seeds on {threads} threads ({sweeps} sweeps): {:.3} / {:.3} s wall, {:.0} trainings/s, {:.1} M Q-updates/s (median); threshold level 1 for {} seeds, paper inversion {:.2} %",
        median.as_secs_f64(),
        min.as_secs_f64(),
        seeds as f64 / median.as_secs_f64(),
        tally.q_updates as f64 / median.as_secs_f64() / 1e6,
        tally.threshold_counts[1],
        tally.paper_inversion as f64 / seeds as f64 * 100.0
    );
}
