//! The on-disk form of a learned table: YAML with a schema version, the state and action
//! labels, and the hyper-parameters it was learned with. Text in, text out: no file I/O here.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::qtable::QTable;

pub const SCHEMA: &str = "miro_rl/qtable";
pub const VERSION: u32 = 1;
/// Largest |Q| a table file may hold: far beyond what these learners reach (rewards are at most
/// 1e6 a step), and far enough from the largest float that learning on it cannot overflow.
pub const MAX_Q: f64 = 1e15;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, strum::Display, strum::IntoStaticStr)]
#[serde(rename_all = "snake_case")]
#[strum(serialize_all = "snake_case")]
pub enum TableKind {
    Energy,
    Engagement,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TableFile {
    pub schema: String,
    pub version: u32,
    pub kind: TableKind,
    /// The person an engagement table belongs to.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub person: Option<String>,
    pub states: Vec<String>,
    pub actions: Vec<String>,
    pub hyperparameters: BTreeMap<String, f64>,
    /// Episodes learned so far.
    pub episodes: u64,
    /// Steps learned so far (engagement).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub steps: Option<u64>,
    /// The exploration parameter in force: epsilon (energy) or the softmax temperature (engagement).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub epsilon: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub temperature: Option<f64>,
    /// The seed a simulated training started from.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// Q-values, one row per state in `states` order, one column per action in `actions` order.
    pub q: Vec<Vec<f64>>,
}

/// Why a table file was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TableError {
    /// Not YAML of the table's form (truncated, garbage, a wrong type, an unknown key).
    #[error("not a valid table file: {0}")]
    Parse(String),
    #[error("schema is {found:?}, expected {SCHEMA:?}")]
    Schema { found: String },
    #[error("schema version {found} is not supported (this build reads {VERSION})")]
    Version { found: u32 },
    #[error("{what} do not match this learner: expected {expected}, found {found}")]
    Mismatch { what: &'static str, expected: String, found: String },
    #[error("table shape is wrong: {0}")]
    Shape(String),
    #[error("Q({state}, {action}) is {value}, not a finite number within ±{MAX_Q:e}")]
    NotFinite { state: String, action: String, value: f64 },
}

impl TableFile {
    /// A file for `table`, labelled. Hyper-parameters as the config reports them.
    pub fn new(
        kind: TableKind,
        states: Vec<String>,
        actions: Vec<String>,
        hyperparameters: Vec<(String, f64)>,
        table: &QTable,
    ) -> Self {
        TableFile {
            schema: SCHEMA.to_string(),
            version: VERSION,
            kind,
            person: None,
            states,
            actions,
            hyperparameters: hyperparameters.into_iter().collect(),
            episodes: 0,
            steps: None,
            epsilon: None,
            temperature: None,
            seed: None,
            q: table.to_rows(),
        }
    }

    pub fn to_yaml(&self) -> String {
        serde_yaml::to_string(self).expect("a table file always serialises")
    }

    /// Parses and checks the schema, version, shape and values; labels are checked by [`Self::table`].
    pub fn from_yaml(text: &str) -> Result<Self, TableError> {
        let f: TableFile = serde_yaml::from_str(text).map_err(|e| TableError::Parse(e.to_string()))?;
        if f.schema != SCHEMA {
            return Err(TableError::Schema { found: f.schema });
        }
        if f.version != VERSION {
            return Err(TableError::Version { found: f.version });
        }
        if f.q.len() != f.states.len() {
            return Err(TableError::Shape(format!("{} rows for {} states", f.q.len(), f.states.len())));
        }
        for (s, row) in f.states.iter().zip(&f.q) {
            if row.len() != f.actions.len() {
                return Err(TableError::Shape(format!(
                    "state {s} has {} values for {} actions",
                    row.len(),
                    f.actions.len()
                )));
            }
            for (a, v) in f.actions.iter().zip(row) {
                if !(v.is_finite() && v.abs() <= MAX_Q) {
                    return Err(TableError::NotFinite { state: s.clone(), action: a.clone(), value: *v });
                }
            }
        }
        if f.states.is_empty() || f.actions.is_empty() {
            return Err(TableError::Shape("no states or no actions".into()));
        }
        for (name, t) in [("temperature", f.temperature), ("epsilon", f.epsilon)] {
            if let Some(t) = t {
                if !(t.is_finite() && t >= 0.0) {
                    return Err(TableError::Shape(format!("{name} {t} is not a finite, non-negative number")));
                }
            }
        }
        if let Some((name, v)) = f.hyperparameters.iter().find(|(_, v)| !v.is_finite()) {
            return Err(TableError::Shape(format!("hyperparameter {name} is {v}, not a finite number")));
        }
        if f.temperature == Some(0.0) {
            return Err(TableError::Shape("temperature 0 is not a softmax temperature".into()));
        }
        Ok(f)
    }

    /// The Q-table, once kind and labels are checked against what the learner expects.
    pub fn table(&self, kind: TableKind, states: &[String], actions: &[String]) -> Result<QTable, TableError> {
        if self.kind != kind {
            return Err(TableError::Mismatch {
                what: "kind",
                expected: kind.to_string(),
                found: self.kind.to_string(),
            });
        }
        if self.states != states {
            return Err(TableError::Mismatch {
                what: "states",
                expected: format!("{states:?}"),
                found: format!("{:?}", self.states),
            });
        }
        if self.actions != actions {
            return Err(TableError::Mismatch {
                what: "actions",
                expected: format!("{actions:?}"),
                found: format!("{:?}", self.actions),
            });
        }
        Ok(QTable::from_rows(&self.q).expect("shape checked when parsed"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::energy;

    fn sample() -> TableFile {
        let mut q = QTable::new(14, 2);
        q.set(3, 1, 0.1 + 0.2);
        q.set(5, 0, -1234.5678e-9);
        TableFile::new(
            TableKind::Energy,
            energy::state_labels(),
            energy::action_labels(),
            vec![("discount".into(), 0.9)],
            &q,
        )
    }

    #[test]
    fn round_trip_is_bit_exact() {
        let f = sample();
        let back = TableFile::from_yaml(&f.to_yaml()).unwrap();
        assert_eq!(back, f);
        let t = back.table(TableKind::Energy, &energy::state_labels(), &energy::action_labels()).unwrap();
        assert_eq!(t.get(3, 1).to_bits(), (0.1f64 + 0.2).to_bits());
    }

    #[test]
    fn mismatches_are_named() {
        let f = sample();
        let e = f.table(TableKind::Engagement, &energy::state_labels(), &energy::action_labels()).unwrap_err();
        assert!(matches!(e, TableError::Mismatch { what: "kind", .. }), "{e}");
        let mut actions = energy::action_labels();
        actions.reverse();
        let e = f.table(TableKind::Energy, &energy::state_labels(), &actions).unwrap_err();
        assert!(e.to_string().starts_with("actions do not match"), "{e}");
    }

    #[test]
    fn corrupt_files_are_refused() {
        let text = sample().to_yaml();
        for cut in [0, 10, text.len() / 2, text.len() - 8] {
            assert!(TableFile::from_yaml(&text[..cut]).is_err(), "cut at {cut}");
        }
        assert!(matches!(TableFile::from_yaml("\u{0}\u{1}garbage: [").unwrap_err(), TableError::Parse(_)));
        let bad = text.replace("version: 1", "version: 9");
        assert_eq!(TableFile::from_yaml(&bad).unwrap_err(), TableError::Version { found: 9 });
        let nan = text.replacen("- 0.0\n", "- .nan\n", 1);
        assert!(matches!(TableFile::from_yaml(&nan).unwrap_err(), TableError::NotFinite { .. }));
    }
}
