//! The energy level (paper Sec. 4.1): epsilon-greedy Q-learning over (playing | charging) x
//! battery level 6..0, actions play / go to dock, trained in a simulated environment.
//!
//! - [`config`]: `config/energy.yaml` (learning, environment, voltage map).
//! - [`env`]: the simulated environment of the paper.
//! - [`train`]: the training loops (a specialised kernel and the generic reference).
//! - [`analysis`]: what a learned table says: the threshold, the paper's inversion, the crossing.
//! - [`online`]: the energy level on the robot: decisions, voltage tracking, online learning.

pub mod analysis;
pub mod config;
pub mod env;
pub mod node;
pub mod online;
pub mod soak;
#[cfg(test)]
mod stale_tests;
pub mod tracker;
pub mod train;

use crate::qtable::QTable;
use crate::table_file::{TableFile, TableKind};

/// The energy level's words (defined in [`crate::vocab`]).
pub use crate::vocab::{EnergyAction, Mode};
pub use analysis::{crossing, paper_inversion, playing_q, threshold, threshold_level, Preferred, Threshold};
pub use config::{EnergyConfig, EnergyFile, EnvironmentParams, LearningParams, OnRobotParams, VoltageMap};
pub use env::{EnergyEnv, Transition};
pub use online::{decide, Decision, OnlineConfig, OnlineEnergy, OnlineStatus, Rule, Step};
pub use tracker::LevelTracker;
pub use train::{train, train_into, EpisodeStats, Trained};

/// Battery levels 0 (nearly empty) ..= 6 (full).
pub const LEVELS: usize = 7;
pub const MAX_LEVEL: u8 = 6;

/// The state index of (mode, level) in the energy table.
pub fn state_index(mode: Mode, level: u8) -> usize {
    debug_assert!(level <= MAX_LEVEL);
    mode as usize * LEVELS + level as usize
}

/// Labels of the table's states, in index order: `playing/0` .. `playing/6`, `charging/0` ..
pub fn state_labels() -> Vec<String> {
    Mode::ALL.iter().flat_map(|m| (0..LEVELS).map(move |l| format!("{}/{l}", m.label()))).collect()
}

pub fn action_labels() -> Vec<String> {
    EnergyAction::ALL.iter().map(|a| a.label().to_string()).collect()
}

/// The file form of an energy table, with the hyper-parameters it was learned with.
pub fn table_file(cfg: &EnergyConfig, table: &QTable, episodes: u64, epsilon: f64, seed: u64) -> TableFile {
    let mut f = TableFile::new(TableKind::Energy, state_labels(), action_labels(), cfg.hyperparameters(), table);
    f.episodes = episodes;
    f.epsilon = Some(epsilon);
    f.seed = Some(seed);
    f
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_are_the_serde_forms() {
        for m in Mode::ALL {
            let yaml = serde_yaml::to_string(&m).unwrap();
            assert_eq!(yaml.trim(), m.label());
            assert_eq!(m.label().parse::<Mode>().unwrap(), m);
        }
        for a in EnergyAction::ALL {
            assert_eq!(serde_yaml::to_string(&a).unwrap().trim(), a.label());
            assert_eq!(a.label().parse::<EnergyAction>().unwrap(), a);
        }
        assert_eq!(EnergyAction::GoToDock.label(), "go_to_dock");
        assert!("Playing".parse::<Mode>().is_err());
        assert_eq!(state_labels()[8], "charging/1");
    }
}
