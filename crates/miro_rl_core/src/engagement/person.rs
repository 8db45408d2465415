//! Person ids, and what the robot has learned about one person.

use super::config::EngagementConfig;
use super::{action_labels, state_labels, MotionState, N_ACTIONS, N_STATES};
use crate::qtable::QTable;
use crate::table_file::{TableFile, TableKind};

/// Why a person id was refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum PersonIdError {
    #[error("the person id is empty")]
    Empty,
    #[error("the person id has {0} characters, more than 64")]
    TooLong(usize),
    #[error("the person id holds {0:?}; only ASCII letters, digits, '-', '_' and '.' are allowed")]
    BadCharacter(char),
    #[error("person ids may not start with '_' or '.' (reserved)")]
    Reserved,
}

/// A person id names a table file, so it is kept to a safe, portable alphabet.
pub fn validate_person_id(id: &str) -> Result<(), PersonIdError> {
    if id.is_empty() {
        return Err(PersonIdError::Empty);
    }
    if id.len() > 64 {
        return Err(PersonIdError::TooLong(id.len()));
    }
    if let Some(c) = id.chars().find(|c| !(c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'))) {
        return Err(PersonIdError::BadCharacter(c));
    }
    if id.starts_with('_') || id.starts_with('.') {
        return Err(PersonIdError::Reserved);
    }
    Ok(())
}

/// What the robot has learned about one person.
#[derive(Debug, Clone, PartialEq)]
pub struct PersonModel {
    pub table: QTable,
    pub temperature: f64,
    pub episodes: u64,
    pub steps: u64,
}

impl PersonModel {
    pub fn new(cfg: &EngagementConfig) -> Self {
        PersonModel {
            table: QTable::new(N_STATES, N_ACTIONS),
            temperature: cfg.initial_temperature,
            episodes: 0,
            steps: 0,
        }
    }

    pub fn probabilities(&self, state: MotionState) -> [f64; N_ACTIONS] {
        let mut p = [0.0; N_ACTIONS];
        crate::policy::softmax_into(self.table.row(state as usize), self.temperature, &mut p);
        p
    }

    /// The file form of this person's table, with the hyper-parameters it was learned with.
    pub fn table_file(&self, person: &str, cfg: &EngagementConfig) -> TableFile {
        let mut f =
            TableFile::new(TableKind::Engagement, state_labels(), action_labels(), cfg.hyperparameters(), &self.table);
        f.person = Some(person.to_string());
        f.episodes = self.episodes;
        f.steps = Some(self.steps);
        f.temperature = Some(self.temperature);
        f
    }

    /// The model a table file holds (its labels already checked by the loader); a file without
    /// a temperature starts from the configured one.
    pub fn from_table_file(file: &TableFile, table: QTable, cfg: &EngagementConfig) -> Self {
        PersonModel {
            table,
            temperature: file.temperature.unwrap_or(cfg.initial_temperature),
            episodes: file.episodes,
            steps: file.steps.unwrap_or(0),
        }
    }
}
