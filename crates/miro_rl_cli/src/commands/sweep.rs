//! `miro-rl sweep-energy`: train many seeds on every core and report how the learned threshold
//! is distributed.

use std::fmt::Write as _;
use std::num::NonZeroUsize;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use miro_rl_core::energy::{self, EnergyConfig, LEVELS};
use rayon::prelude::*;
use serde::Serialize;

use super::energy::{load_config, train};
use super::{config_source, Io, Ordered};
use crate::args::SweepEnergy;
use crate::error::{CliError, Result};

/// The figures of a set of trainings. Sums of integers, so they do not depend on how the seeds
/// were split among threads.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Tally {
    pub trainings: u64,
    /// Seeds per threshold level 0..=6; index 7 counts seeds with no threshold.
    pub threshold_counts: [u64; LEVELS + 1],
    pub clean: u64,
    pub paper_inversion: u64,
    pub depletions: u64,
    pub q_updates: u64,
}

impl Tally {
    /// Adds one training from `seed`.
    pub fn add_seed(&mut self, cfg: &EnergyConfig, seed: u64) {
        let t = train(cfg, seed);
        let (play, dock) = energy::playing_q(&t.table);
        let th = energy::threshold(&t.table, &cfg.voltage_map);
        self.trainings += 1;
        self.threshold_counts[th.map_or(LEVELS, |t| t.level as usize)] += 1;
        self.clean += u64::from(th.is_some_and(|t| t.clean));
        self.paper_inversion += u64::from(energy::paper_inversion(&play, &dock));
        self.depletions += t.episodes.iter().filter(|e| e.depleted).count() as u64;
        self.q_updates += t.episodes.iter().map(|e| u64::from(e.steps)).sum::<u64>();
    }

    pub fn merge(&mut self, o: &Tally) {
        self.trainings += o.trainings;
        for (a, b) in self.threshold_counts.iter_mut().zip(o.threshold_counts) {
            *a += b;
        }
        self.clean += o.clean;
        self.paper_inversion += o.paper_inversion;
        self.depletions += o.depletions;
        self.q_updates += o.q_updates;
    }
}

/// Trains seeds `first_seed .. first_seed + seeds` on a rayon pool of `threads` workers and
/// tallies them. While it runs, `progress` (if any) is called about ten times a second, on the
/// calling thread, with (done, total). Panics if `first_seed + seeds` overflows (the CLI checks
/// it) or if the pool's threads cannot be started.
pub fn sweep(
    cfg: &EnergyConfig,
    first_seed: u64,
    seeds: u64,
    threads: NonZeroUsize,
    progress: Option<&mut dyn FnMut(u64, u64)>,
) -> Tally {
    let threads = (threads.get() as u64).clamp(1, seeds.max(1)) as usize;
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("cannot start the sweep's threads");
    let done = AtomicU64::new(0);
    let work = || {
        pool.install(|| {
            (0..seeds)
                .into_par_iter()
                .fold(Tally::default, |mut tally, i| {
                    tally.add_seed(cfg, first_seed + i);
                    done.fetch_add(1, Ordering::Relaxed);
                    tally
                })
                .reduce(Tally::default, |mut a, b| {
                    a.merge(&b);
                    a
                })
        })
    };
    let Some(report) = progress else { return work() };
    std::thread::scope(|s| {
        let worker = s.spawn(work);
        while !worker.is_finished() {
            report(done.load(Ordering::Relaxed), seeds);
            std::thread::sleep(Duration::from_millis(100));
        }
        report(done.load(Ordering::Relaxed), seeds);
        worker.join().unwrap_or_else(|panic| std::panic::resume_unwind(panic))
    })
}

/// The report of a sweep; its JSON form is `sweep-energy --json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SweepReport {
    pub seeds: u64,
    pub first_seed: u64,
    pub config: String,
    pub threads: usize,
    /// Level (`"0"`..`"6"`, or `"none"`) -> number of seeds; levels no seed learned are left out.
    pub threshold_counts: Ordered<u64>,
    pub clean_fraction: f64,
    pub paper_inversion_count: u64,
    pub paper_inversion_fraction: f64,
    /// Over the seeds whose threshold has a voltage (not none, not level 6).
    pub threshold_voltage_mean: Option<f64>,
    pub threshold_voltage_median: Option<f64>,
    pub mean_depletions: f64,
    pub q_updates: u64,
    pub elapsed_s: f64,
    pub trainings_per_second: f64,
}

/// Mean and median of the threshold voltages, from the per-level counts.
pub fn voltage_stats(counts: &[u64; LEVELS + 1], level_min_voltage: &[f64]) -> (Option<f64>, Option<f64>) {
    // Voltages rise with the level, so the levels in order are the voltages sorted.
    let values: Vec<(f64, u64)> =
        (0..LEVELS).filter_map(|l| level_min_voltage.get(l).map(|v| (*v, counts[l]))).filter(|(_, n)| *n > 0).collect();
    let n: u64 = values.iter().map(|(_, c)| c).sum();
    if n == 0 {
        return (None, None);
    }
    let mean = values.iter().map(|(v, c)| v * *c as f64).sum::<f64>() / n as f64;
    let nth = |k: u64| {
        let mut seen = 0;
        for (v, c) in &values {
            seen += c;
            if k < seen {
                return *v;
            }
        }
        values[values.len() - 1].0
    };
    let median = (nth((n - 1) / 2) + nth(n / 2)) / 2.0;
    (Some(mean), Some(median))
}

impl SweepReport {
    pub fn new(args: &SweepEnergy, cfg: &EnergyConfig, tally: &Tally, threads: usize, elapsed: Duration) -> Self {
        let n = tally.trainings.max(1) as f64;
        let threshold_counts = (0..=LEVELS)
            .filter(|&l| tally.threshold_counts[l] > 0)
            .map(|l| {
                let key = if l == LEVELS { "none".to_string() } else { l.to_string() };
                (key, tally.threshold_counts[l])
            })
            .collect();
        let (mean, median) = voltage_stats(&tally.threshold_counts, &cfg.voltage_map.level_min_voltage);
        let secs = elapsed.as_secs_f64();
        SweepReport {
            seeds: tally.trainings,
            first_seed: args.first_seed,
            config: config_source(args.config.as_deref()),
            threads,
            threshold_counts,
            clean_fraction: tally.clean as f64 / n,
            paper_inversion_count: tally.paper_inversion,
            paper_inversion_fraction: tally.paper_inversion as f64 / n,
            threshold_voltage_mean: mean,
            threshold_voltage_median: median,
            mean_depletions: tally.depletions as f64 / n,
            q_updates: tally.q_updates,
            elapsed_s: secs,
            trainings_per_second: if secs > 0.0 { tally.trainings as f64 / secs } else { 0.0 },
        }
    }

    pub fn to_text(&self) -> String {
        let mut s = String::new();
        let last = self.first_seed + (self.seeds - 1);
        let _ = writeln!(
            s,
            "Energy sweep: {} seeds ({}..={}) on {} threads (config: {})",
            self.seeds, self.first_seed, last, self.threads, self.config
        );
        let _ = writeln!(s);
        let _ = writeln!(s, "Learned threshold (highest level where the dock is preferred while playing):");
        let count = |k: &str| self.threshold_counts.0.iter().find(|(key, _)| key == k).map_or(0, |(_, c)| *c);
        for key in (0..LEVELS).rev().map(|l| l.to_string()).chain(["none".to_string()]) {
            let c = count(&key);
            let frac = c as f64 / self.seeds as f64;
            let bar = "#".repeat((frac * 40.0).round() as usize);
            let name = if key == "none" { "none".to_string() } else { format!("level {key}") };
            let _ = writeln!(s, "  {name:<8} {c:>8}  {:>6.2} %  {bar}", frac * 100.0);
        }
        let _ = writeln!(s);
        let _ = writeln!(
            s,
            "The paper's inversion (dock at level 1, play at 2..6): {} of {} seeds = {:.2} %",
            self.paper_inversion_count,
            self.seeds,
            self.paper_inversion_fraction * 100.0
        );
        let _ = writeln!(s, "Clean thresholds (play at every level above): {:.2} %", self.clean_fraction * 100.0);
        match (self.threshold_voltage_mean, self.threshold_voltage_median) {
            (Some(mean), Some(median)) => {
                let _ = writeln!(s, "Threshold voltage: mean {mean:.3} V, median {median:.2} V");
            }
            _ => {
                let _ = writeln!(s, "Threshold voltage: none learned");
            }
        }
        let _ = writeln!(s, "Mean depletions per training: {:.2}", self.mean_depletions);
        let _ = writeln!(
            s,
            "Wall time {:.3} s: {:.0} trainings/s, {:.1} M Q-updates/s",
            self.elapsed_s,
            self.trainings_per_second,
            if self.elapsed_s > 0.0 { self.q_updates as f64 / self.elapsed_s / 1e6 } else { 0.0 }
        );
        s
    }
}

/// A one-line progress bar, redrawn in place.
pub fn progress_line(done: u64, total: u64, elapsed: Duration) -> String {
    let frac = if total == 0 { 1.0 } else { done as f64 / total as f64 };
    let width = 30;
    let filled = ((frac * width as f64) as usize).min(width);
    format!(
        "\r[{}{}] {done}/{total} seeds {:>5.1} % {:>6.1} s",
        "#".repeat(filled),
        "-".repeat(width - filled),
        frac * 100.0,
        elapsed.as_secs_f64()
    )
}

pub fn run(args: &SweepEnergy, io: &mut Io<'_>) -> Result<()> {
    let cfg = load_config(args.config.as_deref())?;
    let threads = (args.threads.get() as u64).min(args.seeds) as usize;
    let start = Instant::now();
    let tally = if io.progress {
        let err = &mut *io.err;
        let mut draw = |done: u64, total: u64| {
            let _ = err.write_all(progress_line(done, total, start.elapsed()).as_bytes());
            let _ = err.flush();
        };
        let t = sweep(&cfg, args.first_seed, args.seeds, args.threads, Some(&mut draw));
        let _ = writeln!(io.err);
        t
    } else {
        sweep(&cfg, args.first_seed, args.seeds, args.threads, None)
    };
    let elapsed = start.elapsed();
    if tally.trainings != args.seeds {
        return Err(CliError::failure(format!("trained {} seeds of {}", tally.trainings, args.seeds)));
    }
    let report = SweepReport::new(args, &cfg, &tally, threads, elapsed);
    io.report(args.json, &report, SweepReport::to_text)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_split_among_threads_does_not_change_the_tally() {
        let cfg = EnergyConfig::default();
        let one = sweep(&cfg, 5, 40, NonZeroUsize::new(1).unwrap(), None);
        let three = sweep(&cfg, 5, 40, NonZeroUsize::new(3).unwrap(), None);
        assert_eq!(one, three);
        assert_eq!(one.trainings, 40);
        assert_eq!(one.threshold_counts.iter().sum::<u64>(), 40);
        let mut serial = Tally::default();
        for seed in 5..45 {
            serial.add_seed(&cfg, seed);
        }
        assert_eq!(serial, one);
    }

    #[test]
    fn progress_reaches_the_end() {
        let mut last = (0, 0);
        let mut p = |d, t| last = (d, t);
        sweep(&EnergyConfig::default(), 0, 8, NonZeroUsize::new(2).unwrap(), Some(&mut p));
        assert_eq!(last, (8, 8));
    }

    #[test]
    fn voltage_stats_from_counts() {
        let v = [4.2, 4.4, 4.6, 4.8, 5.0, 5.2];
        let mut c = [0u64; LEVELS + 1];
        c[1] = 3;
        c[2] = 1;
        c[LEVELS] = 5;
        let (mean, median) = voltage_stats(&c, &v);
        assert!((mean.unwrap() - (3.0 * 4.4 + 4.6) / 4.0).abs() < 1e-12);
        assert_eq!(median, Some(4.4));
        c[2] = 3;
        assert!((voltage_stats(&c, &v).1.unwrap() - 4.5).abs() < 1e-12);
        assert_eq!(voltage_stats(&[0; LEVELS + 1], &v), (None, None));
        // Level 6 has no upper boundary: no voltage.
        let mut top = [0u64; LEVELS + 1];
        top[6] = 2;
        assert_eq!(voltage_stats(&top, &v), (None, None));
    }
}
