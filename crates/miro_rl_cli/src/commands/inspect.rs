//! `miro-rl inspect`: print any table file readably. The file is only read.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use miro_rl_core::energy;
use miro_rl_core::policy::softmax;
use miro_rl_core::qtable::argmax;
use miro_rl_core::table_file::{TableFile, TableKind};
use serde::Serialize;

use super::Io;
use crate::args::Inspect;
use crate::error::Result;

/// The report of a table; its JSON form is `inspect --json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct InspectReport {
    pub path: PathBuf,
    pub schema: String,
    pub version: u32,
    pub kind: TableKind,
    pub person: Option<String>,
    pub episodes: u64,
    pub steps: Option<u64>,
    pub epsilon: Option<f64>,
    pub temperature: Option<f64>,
    pub seed: Option<u64>,
    pub hyperparameters: BTreeMap<String, f64>,
    pub states: Vec<String>,
    pub actions: Vec<String>,
    pub q: Vec<Vec<f64>>,
    /// Greedy action label per state (ties go to the first action).
    pub greedy: Vec<String>,
    /// Softmax probabilities per state at the stored temperature (engagement tables).
    pub probabilities: Option<Vec<Vec<f64>>>,
    /// For an energy table with the standard labels: the highest level where the dock is
    /// preferred while playing.
    pub threshold_level: Option<u8>,
}

impl InspectReport {
    pub fn new(path: &Path, f: TableFile) -> Self {
        let greedy = f.q.iter().map(|row| f.actions[argmax(row)].clone()).collect();
        let probabilities = match (f.kind, f.temperature) {
            (TableKind::Engagement, Some(t)) if t > 0.0 => Some(f.q.iter().map(|row| softmax(row, t)).collect()),
            _ => None,
        };
        let threshold_level = f
            .table(TableKind::Energy, &energy::state_labels(), &energy::action_labels())
            .ok()
            .and_then(|t| energy::threshold_level(&t));
        InspectReport {
            path: path.to_path_buf(),
            schema: f.schema,
            version: f.version,
            kind: f.kind,
            person: f.person,
            episodes: f.episodes,
            steps: f.steps,
            epsilon: f.epsilon,
            temperature: f.temperature,
            seed: f.seed,
            hyperparameters: f.hyperparameters,
            states: f.states,
            actions: f.actions,
            q: f.q,
            greedy,
            probabilities,
            threshold_level,
        }
    }

    fn grid(&self, s: &mut String, title: &str, rows: &[Vec<f64>], decimals: usize) {
        let sw = self.states.iter().map(|l| l.len()).max().unwrap_or(0).max(5);
        let cw = self.actions.iter().map(|l| l.len()).max().unwrap_or(0).max(10) + 1;
        let _ = writeln!(s, "{title}");
        let mut header = format!("  {:<sw$}", "state");
        for a in &self.actions {
            let _ = write!(header, " {a:>cw$}");
        }
        let _ = writeln!(s, "{header}   greedy");
        for ((state, row), greedy) in self.states.iter().zip(rows).zip(&self.greedy) {
            let g = argmax(row);
            let mut line = format!("  {state:<sw$}");
            for (a, v) in row.iter().enumerate() {
                let cell = format!("{v:.decimals$}{}", if a == g { "*" } else { " " });
                let _ = write!(line, " {cell:>cw$}");
            }
            let _ = writeln!(s, "{line}   {greedy}");
        }
    }

    pub fn to_text(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(s, "{}", self.path.display());
        let _ = writeln!(s, "  schema       {} v{}", self.schema, self.version);
        let _ = writeln!(s, "  kind         {}", self.kind);
        if let Some(p) = &self.person {
            let _ = writeln!(s, "  person       {p}");
        }
        let _ = writeln!(s, "  episodes     {}", self.episodes);
        if let Some(n) = self.steps {
            let _ = writeln!(s, "  steps        {n}");
        }
        if let Some(e) = self.epsilon {
            let _ = writeln!(s, "  epsilon      {e}");
        }
        if let Some(t) = self.temperature {
            let _ = writeln!(s, "  temperature  {t}");
        }
        if let Some(seed) = self.seed {
            let _ = writeln!(s, "  seed         {seed}");
        }
        if self.hyperparameters.is_empty() {
            let _ = writeln!(s, "  hyperparameters: none recorded");
        } else {
            let _ = writeln!(s, "  hyperparameters:");
            let w = self.hyperparameters.keys().map(|k| k.len()).max().unwrap_or(0);
            for (k, v) in &self.hyperparameters {
                let _ = writeln!(s, "    {k:<w$}  {v}");
            }
        }
        let _ = writeln!(s);
        self.grid(&mut s, "Q-values (* greedy):", &self.q, 3);
        if let Some(p) = &self.probabilities {
            let _ = writeln!(s);
            let t = self.temperature.unwrap_or(f64::NAN);
            self.grid(&mut s, &format!("Softmax probabilities at temperature {t}:"), p, 3);
        }
        if self.kind == TableKind::Energy {
            let _ = writeln!(s);
            match self.threshold_level {
                Some(l) => {
                    let _ = writeln!(
                        s,
                        "Threshold: level {l} (the highest level at which the dock is preferred while playing)"
                    );
                }
                None => {
                    let _ = writeln!(s, "Threshold: none (play preferred at every level while playing)");
                }
            }
        }
        s
    }
}

pub fn run(args: &Inspect, io: &mut Io<'_>) -> Result<()> {
    let f = miro_rl_store::read_table_file(&args.table)?;
    let report = InspectReport::new(&args.table, f);
    io.report(args.json, &report, InspectReport::to_text)
}

#[cfg(test)]
mod tests {
    use super::*;
    use miro_rl_core::engagement;
    use miro_rl_core::QTable;

    #[test]
    fn engagement_tables_show_probabilities() {
        let mut q = QTable::new(4, 3);
        q.set(0, 2, 10.0);
        let mut f = TableFile::new(
            TableKind::Engagement,
            engagement::state_labels(),
            engagement::action_labels(),
            vec![("learning_rate".into(), 0.5)],
            &q,
        );
        f.person = Some("alice".into());
        f.temperature = Some(1.0);
        let r = InspectReport::new(Path::new("t.yaml"), f);
        assert_eq!(r.greedy[0], "detect_face");
        let p = r.probabilities.as_ref().unwrap();
        assert!(p[0][2] > 0.99 && (p[1][0] - 1.0 / 3.0).abs() < 1e-12);
        let text = r.to_text();
        for part in ["person       alice", "Softmax probabilities at temperature 1", "10.000*", "detect_face"] {
            assert!(text.contains(part), "{part} missing from\n{text}");
        }
        assert_eq!(r.threshold_level, None);
    }
}
