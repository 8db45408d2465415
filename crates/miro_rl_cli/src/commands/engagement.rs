//! `miro-rl simulate-engagement`: the engagement level against a synthetic user.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use miro_rl_core::engagement::{
    EngageAction, EngagementConfig, EngagementFile, MotionState, PersonModel, N_ACTIONS, N_STATES,
};
use miro_rl_core::persona::{self, EpisodeRecord, Persona};
use miro_rl_core::table_file::TableFile;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::Serialize;

use super::{config_source, Io, Ordered};
use crate::args::SimulateEngagement;
use crate::error::{CliError, Result};
use crate::plot::{Chart, Figure, LegendEntry, Marker, Series, COLORS};

const MARKERS: [Marker; N_ACTIONS] = [Marker::Circle, Marker::Square, Marker::Triangle];

/// Loads an engagement config file (top-level key `engagement:`), or the built-in defaults.
pub fn load_config(path: Option<&Path>) -> Result<EngagementConfig> {
    match path {
        Some(p) => Ok(miro_rl_store::load_config::<EngagementFile>(p)?.engagement),
        None => Ok(EngagementConfig::default()),
    }
}

/// One episode: the core's record and the probability of the liked action per motion state.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Episode {
    #[serde(flatten)]
    pub record: EpisodeRecord,
    /// Per motion state, the probability of the persona's liked action (null: no liking there).
    pub liked_probability: [Option<f64>; N_STATES],
}

/// The learned model at the end.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Final {
    pub temperature: f64,
    pub episodes: u64,
    pub steps: u64,
    /// State label -> action label -> value.
    pub q: Ordered<Ordered<f64>>,
    pub probabilities: Ordered<Ordered<f64>>,
    /// State label -> greedy action label.
    pub greedy: Ordered<String>,
}

/// The report of a simulation; its JSON form is `simulate-engagement --json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EngagementReport {
    /// The persona's name (the person id the robot learns for).
    pub persona: String,
    pub description: String,
    pub persona_file: PathBuf,
    pub config: String,
    pub seed: u64,
    pub episodes: Vec<Episode>,
    #[serde(rename = "final")]
    pub final_: Final,
    /// State label -> the action the persona likes there.
    pub liked: Ordered<String>,
    /// States where the greedy action is the liked one, and how many states have a liking.
    pub greedy_matches_liked: usize,
    pub liked_states: usize,
    pub out: Option<PathBuf>,
    pub plot: Option<PathBuf>,
}

fn action_label(i: usize) -> &'static str {
    EngageAction::ALL[i].label()
}

fn per_state<T>(f: impl Fn(MotionState) -> T) -> Ordered<T> {
    MotionState::ALL.iter().map(|s| (s.label().to_string(), f(*s))).collect()
}

fn per_action(row: &[f64]) -> Ordered<f64> {
    row.iter().enumerate().map(|(a, v)| (action_label(a).to_string(), *v)).collect()
}

impl EngagementReport {
    pub fn new(
        persona: &Persona,
        persona_file: &Path,
        config: String,
        seed: u64,
        model: &PersonModel,
        records: Vec<EpisodeRecord>,
    ) -> Self {
        let liked_index = |s: MotionState| persona.likes.get(&s).map(|a| *a as usize);
        let episodes = records
            .into_iter()
            .map(|record| {
                let mut liked_probability = [None; N_STATES];
                for s in MotionState::ALL {
                    liked_probability[s as usize] = liked_index(s).map(|a| record.probabilities[s as usize][a]);
                }
                Episode { record, liked_probability }
            })
            .collect();
        let greedy = |s: MotionState| model.table.greedy(s as usize);
        let final_ = Final {
            temperature: model.temperature,
            episodes: model.episodes,
            steps: model.steps,
            q: per_state(|s| per_action(model.table.row(s as usize))),
            probabilities: per_state(|s| per_action(&model.probabilities(s))),
            greedy: per_state(|s| action_label(greedy(s)).to_string()),
        };
        let liked = persona.likes.iter().map(|(s, a)| (s.label().to_string(), a.label().to_string())).collect();
        EngagementReport {
            persona: persona.name.clone(),
            description: persona.description.clone(),
            persona_file: persona_file.to_path_buf(),
            config,
            seed,
            episodes,
            final_,
            liked,
            greedy_matches_liked: persona.likes.iter().filter(|(s, a)| greedy(**s) == **a as usize).count(),
            liked_states: persona.likes.len(),
            out: None,
            plot: None,
        }
    }

    fn liked_of(&self, s: MotionState) -> Option<&str> {
        self.liked.0.iter().find(|(k, _)| k == s.label()).map(|(_, v)| v.as_str())
    }

    pub fn to_text(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "Engagement level: {} episodes with persona {} ({}), seed {} (config: {})",
            self.episodes.len(),
            self.persona,
            self.persona_file.display(),
            self.seed,
            self.config
        );
        if !self.description.is_empty() {
            let _ = writeln!(s, "  {}", self.description);
        }
        let likes: Vec<String> = MotionState::ALL
            .iter()
            .map(|st| format!("{} -> {}", st.label(), self.liked_of(*st).unwrap_or("(none)")))
            .collect();
        let _ = writeln!(s, "  likes: {}", likes.join(", "));
        let _ = writeln!(s);
        let _ = writeln!(s, "Per episode, the probability of the liked action in each motion state:");
        let _ = writeln!(
            s,
            "  {:>7} {:>5} {:>8} {:>11}  {:>8} {:>13} {:>19} {:>14}",
            "episode",
            "steps",
            "rewarded",
            "temperature",
            "inactive",
            "tracking_ball",
            "responding_to_sound",
            "detecting_face"
        );
        for e in &self.episodes {
            let r = &e.record;
            let p: Vec<String> = e.liked_probability.iter().map(|p| super::fmt_opt(*p, 0, 3)).collect();
            let _ = writeln!(
                s,
                "  {:>7} {:>5} {:>8} {:>11.3}  {:>8} {:>13} {:>19} {:>14}",
                r.episode, r.steps, r.rewarded, r.temperature, p[0], p[1], p[2], p[3]
            );
        }
        let _ = writeln!(s);
        let f = &self.final_;
        let _ = writeln!(
            s,
            "Final model: temperature {:.3}, {} episodes, {} steps  (* greedy action)",
            f.temperature, f.episodes, f.steps
        );
        let mut header = format!("  {:<20}", "state");
        for a in EngageAction::ALL {
            let _ = write!(header, " {:>22}", format!("{} Q / P", a.label()));
        }
        let _ = writeln!(s, "{header}  greedy / liked");
        for (i, st) in MotionState::ALL.iter().enumerate() {
            let mut line = format!("  {:<20}", st.label());
            let greedy = &f.greedy.0[i].1;
            for (a, act) in EngageAction::ALL.iter().enumerate() {
                let q = f.q.0[i].1 .0[a].1;
                let p = f.probabilities.0[i].1 .0[a].1;
                let mark = if greedy == act.label() { '*' } else { ' ' };
                let _ = write!(line, " {:>22}", format!("{q:.2} / {p:.3}{mark}"));
            }
            let verdict = match self.liked_of(*st) {
                Some(l) if l == greedy => format!("{greedy}  matches the liking"),
                Some(l) => format!("{greedy}  (liked: {l})"),
                None => format!("{greedy}  (no liking)"),
            };
            let _ = writeln!(s, "{line}  {verdict}");
        }
        let _ = writeln!(
            s,
            "The greedy action is the liked one in {} of {} states with a liking.",
            self.greedy_matches_liked, self.liked_states
        );
        if let Some(p) = &self.out {
            let _ = writeln!(s, "table saved to {}", p.display());
        }
        if let Some(p) = &self.plot {
            let _ = writeln!(s, "plot written to {}", p.display());
        }
        s
    }

    /// The paper's Fig. 4 idea: per motion state, each action's probability across episodes
    /// (episode 0 is before any learning), the liked action drawn thick.
    pub fn figure(&self) -> Figure {
        let n = self.episodes.len();
        let charts = MotionState::ALL
            .iter()
            .map(|st| {
                let liked = self.liked_of(*st);
                let series = EngageAction::ALL
                    .iter()
                    .enumerate()
                    .map(|(a, act)| {
                        let mut points = vec![(0.0, 1.0 / N_ACTIONS as f64)];
                        points.extend(
                            self.episodes
                                .iter()
                                .map(|e| (e.record.episode as f64, e.record.probabilities[*st as usize][a])),
                        );
                        let mut se = Series::new(act.label(), COLORS[a], points, MARKERS[a]);
                        se.emphasis = liked == Some(act.label());
                        se
                    })
                    .collect();
                Chart {
                    title: match liked {
                        Some(l) => format!("in state {}: likes {l}", st.label()),
                        None => format!("in state {}", st.label()),
                    },
                    x_label: "episode".to_string(),
                    y_label: "probability".to_string(),
                    x_range: Some((0.0, n.max(1) as f64)),
                    y_range: Some((0.0, 1.0)),
                    x_ticks: None,
                    y_ticks: Some(vec![0.0, 0.25, 0.5, 0.75, 1.0]),
                    series,
                    vlines: Vec::new(),
                    legend: false,
                }
            })
            .collect();
        let mut legend: Vec<LegendEntry> = EngageAction::ALL
            .iter()
            .enumerate()
            .map(|(a, act)| LegendEntry {
                name: act.label().to_string(),
                color: COLORS[a].to_string(),
                marker: MARKERS[a],
                emphasis: false,
            })
            .collect();
        legend.push(LegendEntry {
            name: "thick: the liked action".to_string(),
            color: "#555555".to_string(),
            marker: Marker::None,
            emphasis: true,
        });
        Figure::grid(
            format!("Engagement level: action probabilities per motion state ({})", self.persona),
            charts,
            2,
            (470.0, 300.0),
            legend,
        )
    }
}

/// The engagement table `--out` saves.
pub fn table_file(cfg: &EngagementConfig, persona: &Persona, seed: u64, m: &PersonModel) -> TableFile {
    let mut f = m.table_file(&persona.name, cfg);
    f.seed = Some(seed);
    f
}

pub fn run(args: &SimulateEngagement, io: &mut Io<'_>) -> Result<()> {
    let persona: Persona = miro_rl_store::load_config(&args.persona)?;
    let cfg = load_config(args.config.as_deref())?;
    let run = &args.run;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(run.seed);
    let (learner, records) = persona::simulate(&cfg, &persona, args.episodes, &mut rng);
    let model = learner
        .model(&persona.name)
        .ok_or_else(|| CliError::failure(format!("the learner has no model for {}", persona.name)))?;
    let mut report =
        EngagementReport::new(&persona, &args.persona, config_source(args.config.as_deref()), run.seed, model, records);
    report.out = run.save(|| table_file(&cfg, &persona, run.seed, model))?;
    report.plot = run.draw(|| report.figure(), io)?;
    io.report(run.json, &report, EngagementReport::to_text)
}
