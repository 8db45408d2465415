//! `miro-rl train-energy`: train the energy level once and report the learned threshold.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use miro_rl_core::energy::{self, crossing, paper_inversion, EnergyConfig, EnergyFile, Preferred, Trained, LEVELS};
use miro_rl_core::table_file::TableFile;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::Serialize;

use super::{config_source, Io};
use crate::args::TrainEnergy;
use crate::error::Result;
use crate::plot::{Chart, Figure, Marker, Series, VLine, COLORS};

/// Loads an energy config file (top-level key `energy:`), or the built-in paper defaults.
pub fn load_config(path: Option<&Path>) -> Result<EnergyConfig> {
    match path {
        Some(p) => Ok(miro_rl_store::load_config::<EnergyFile>(p)?.energy),
        None => Ok(EnergyConfig::default()),
    }
}

/// One training from `seed`.
pub fn train(cfg: &EnergyConfig, seed: u64) -> Trained {
    energy::train(cfg, &mut Xoshiro256PlusPlus::seed_from_u64(seed))
}

/// The report of one training; its JSON form is `train-energy --json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EnergyReport {
    pub seed: u64,
    /// The config file, or `built-in default`.
    pub config: String,
    pub episodes: usize,
    pub final_epsilon: f64,
    /// Episodes that ended with the battery flat while playing.
    pub depletions: usize,
    /// Q-updates made (one per step of every episode).
    pub q_updates: u64,
    /// Playing state, indexed by battery level 0..=6.
    pub q_play: [f64; LEVELS],
    pub q_dock: [f64; LEVELS],
    pub preferred: [Preferred; LEVELS],
    /// Highest level at which the dock is preferred while playing.
    pub threshold_level: Option<u8>,
    /// The voltage below which the robot goes to charge (upper boundary of the threshold level).
    pub threshold_voltage: Option<f64>,
    /// Play preferred at every level above the threshold.
    pub clean: bool,
    /// The paper's result: the dock preferred at level 1, play at levels 2..=6.
    pub paper_inversion: bool,
    /// Where the linear interpolation of Q(play) - Q(dock) crosses zero between the threshold
    /// level and the next one up (a fractional level).
    pub crossing_level: Option<f64>,
    /// The voltage map used: lowest voltage of levels 1..=6.
    pub level_min_voltage: Vec<f64>,
    /// The whole table: labels and one row of Q-values per state.
    pub states: Vec<String>,
    pub actions: Vec<String>,
    pub q: Vec<Vec<f64>>,
    /// Files written, if any.
    pub out: Option<PathBuf>,
    pub plot: Option<PathBuf>,
}

impl EnergyReport {
    pub fn new(cfg: &EnergyConfig, config: String, seed: u64, t: &Trained) -> Self {
        let (q_play, q_dock) = energy::playing_q(&t.table);
        let th = energy::threshold(&t.table, &cfg.voltage_map);
        let preferred = Preferred::per_level(&q_play, &q_dock);
        EnergyReport {
            seed,
            config,
            episodes: t.episodes.len(),
            final_epsilon: t.final_epsilon,
            depletions: t.episodes.iter().filter(|e| e.depleted).count(),
            q_updates: t.episodes.iter().map(|e| u64::from(e.steps)).sum(),
            q_play,
            q_dock,
            preferred,
            threshold_level: th.map(|t| t.level),
            threshold_voltage: th.and_then(|t| t.voltage),
            clean: th.is_some_and(|t| t.clean),
            paper_inversion: paper_inversion(&q_play, &q_dock),
            crossing_level: th.and_then(|t| crossing(&q_play, &q_dock, t.level)),
            level_min_voltage: cfg.voltage_map.level_min_voltage.clone(),
            states: energy::state_labels(),
            actions: energy::action_labels(),
            q: t.table.to_rows(),
            out: None,
            plot: None,
        }
    }

    /// The voltage band of a level, for the readable table.
    fn band(&self, level: usize) -> String {
        let v = &self.level_min_voltage;
        match level {
            0 => format!("below {:.2} V", v[0]),
            l if l == LEVELS - 1 => format!("{:.2} V and up", v[l - 1]),
            l => format!("{:.2}-{:.2} V", v[l - 1], v[l]),
        }
    }

    /// The readable report.
    pub fn to_text(&self) -> String {
        let mut s = String::new();
        let _ =
            writeln!(s, "Energy level: {} episodes from seed {} (config: {})", self.episodes, self.seed, self.config);
        let _ = writeln!(
            s,
            "  final epsilon {:.4}; {} of {} episodes ended with a flat battery; {} Q-updates",
            self.final_epsilon, self.depletions, self.episodes, self.q_updates
        );
        let _ = writeln!(s);
        let _ = writeln!(s, "Playing state, by battery level:");
        let _ = writeln!(s, "  {:>5}  {:<16} {:>10} {:>10}  preferred", "level", "voltage", "Q(play)", "Q(dock)");
        for l in (0..LEVELS).rev() {
            let pref = match self.preferred[l] {
                Preferred::Play => "play".to_string(),
                Preferred::GoToDock => "GO TO DOCK".to_string(),
                Preferred::Tie if l == 0 => "- (flat: the episode ends)".to_string(),
                Preferred::Tie => "- (tie)".to_string(),
            };
            let _ = writeln!(
                s,
                "  {:>5}  {:<16} {:>10.2} {:>10.2}  {}",
                l,
                self.band(l),
                self.q_play[l],
                self.q_dock[l],
                pref
            );
        }
        let _ = writeln!(s);
        match self.threshold_level {
            None => {
                let _ = writeln!(s, "Threshold: none (play is preferred at every level)");
            }
            Some(level) => {
                let band = if (level as usize) < LEVELS - 1 {
                    format!("between levels {} and {}", level + 1, level)
                } else {
                    "at the top level (the dock is preferred even when full)".to_string()
                };
                let _ = writeln!(
                    s,
                    "Threshold: {band}{}",
                    if self.clean { "" } else { " (not clean: play is not preferred at every level above it)" }
                );
                if let Some(v) = self.threshold_voltage {
                    let _ = writeln!(s, "  go to dock below {v:.2} V");
                }
                if let Some(x) = self.crossing_level {
                    let _ = writeln!(s, "  Q(play) and Q(go to dock) cross at level {x:.2}");
                }
            }
        }
        let _ = writeln!(
            s,
            "  the paper's inversion (dock at level 1, play at 2..6): {}",
            if self.paper_inversion { "yes" } else { "no" }
        );
        if let Some(p) = &self.out {
            let _ = writeln!(s, "table saved to {}", p.display());
        }
        if let Some(p) = &self.plot {
            let _ = writeln!(s, "plot written to {}", p.display());
        }
        s
    }

    /// The paper's Fig. 3: Q(play) and Q(go to dock) against the battery level, playing state.
    pub fn figure(&self) -> Figure {
        let points = |q: &[f64; LEVELS]| q.iter().enumerate().map(|(l, v)| (l as f64, *v)).collect::<Vec<_>>();
        let mut vlines = Vec::new();
        if let Some(x) = self.crossing_level {
            let label = match self.threshold_voltage {
                Some(v) => format!("go to dock below {v:.2} V"),
                None => "crossing".to_string(),
            };
            vlines.push(VLine { x, label, color: "#444444".to_string() });
        }
        let chart = Chart {
            title: format!("Energy level: Q-values while playing (seed {})", self.seed),
            x_label: "battery level".to_string(),
            y_label: "Q-value".to_string(),
            x_range: Some((-0.3, (LEVELS - 1) as f64 + 0.3)),
            y_range: None,
            x_ticks: Some((0..LEVELS).map(|l| l as f64).collect()),
            y_ticks: None,
            series: vec![
                Series::new("Q(play)", COLORS[0], points(&self.q_play), Marker::Circle),
                Series::new("Q(go to dock)", COLORS[1], points(&self.q_dock), Marker::Square),
            ],
            vlines,
            legend: true,
        };
        Figure::single(chart, 720.0, 460.0)
    }

    /// The table file `--out` saves.
    pub fn table_file(cfg: &EnergyConfig, seed: u64, t: &Trained) -> TableFile {
        energy::table_file(cfg, &t.table, t.episodes.len() as u64, t.final_epsilon, seed)
    }
}

pub fn run(args: &TrainEnergy, io: &mut Io<'_>) -> Result<()> {
    let cfg = load_config(args.config.as_deref())?;
    let run = &args.run;
    let trained = train(&cfg, run.seed);
    let mut report = EnergyReport::new(&cfg, config_source(args.config.as_deref()), run.seed, &trained);
    report.out = run.save(|| EnergyReport::table_file(&cfg, run.seed, &trained))?;
    report.plot = run.draw(|| report.figure(), io)?;
    io.report(run.json, &report, EnergyReport::to_text)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_seed_0_has_the_papers_threshold() {
        let cfg = EnergyConfig::default();
        let t = train(&cfg, 0);
        let r = EnergyReport::new(&cfg, "built-in default".into(), 0, &t);
        assert_eq!(r.threshold_level, Some(1));
        assert_eq!(r.threshold_voltage, Some(4.4));
        assert!(r.clean && r.paper_inversion);
        let x = r.crossing_level.unwrap();
        assert!((1.0..=2.0).contains(&x));
        let text = r.to_text();
        assert!(text.contains("between levels 2 and 1") && text.contains("go to dock below 4.40 V"), "{text}");
        let svg = r.figure().to_svg();
        assert!(svg.contains("Q(play)") && svg.contains("Q(go to dock)") && svg.contains("4.40 V"));
    }
}
