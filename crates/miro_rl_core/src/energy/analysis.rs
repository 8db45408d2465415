//! What a learned energy table says: Q-values while playing, the threshold and its voltage, the
//! paper's inversion, where Q(play) and Q(go to dock) cross, and the readable reason for a
//! decision. Shared by the CLI's reports, the acceptance tests and the battery learner.

use serde::Serialize;

use super::{state_index, Decision, EnergyAction, Mode, VoltageMap, LEVELS};
use crate::qtable::QTable;

/// Q(play) and Q(go to dock) in the playing state, indexed by level 0..=6.
pub fn playing_q(table: &QTable) -> ([f64; LEVELS], [f64; LEVELS]) {
    let mut play = [0.0; LEVELS];
    let mut dock = [0.0; LEVELS];
    for level in 0..LEVELS {
        let row = table.row(state_index(Mode::Playing, level as u8));
        play[level] = row[EnergyAction::Play as usize];
        dock[level] = row[EnergyAction::GoToDock as usize];
    }
    (play, dock)
}

/// The learned charging threshold: the highest level at which, while playing, Q(go to dock)
/// exceeds Q(play). `None` when the table never prefers the dock.
pub fn threshold_level(table: &QTable) -> Option<u8> {
    let (play, dock) = playing_q(table);
    (0..LEVELS).rev().find(|&l| dock[l] > play[l]).map(|l| l as u8)
}

/// The learned threshold with its voltage band.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Threshold {
    /// Highest level at which the dock is preferred while playing.
    pub level: u8,
    /// The voltage below which the robot is at `level`: where it decides to go and charge.
    pub voltage: Option<f64>,
    /// True when play is preferred at every level above `level` (a single, clean inversion).
    pub clean: bool,
}

pub fn threshold(table: &QTable, map: &VoltageMap) -> Option<Threshold> {
    let level = threshold_level(table)?;
    let (play, dock) = playing_q(table);
    let clean = (level as usize + 1..LEVELS).all(|l| play[l] > dock[l]);
    Some(Threshold { level, voltage: map.upper_boundary(level), clean })
}

/// Which action the playing state prefers at a level.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, strum::IntoStaticStr)]
#[serde(rename_all = "snake_case")]
#[strum(serialize_all = "snake_case")]
pub enum Preferred {
    Play,
    GoToDock,
    /// Equal values: at level 0 (a flat battery ends the episode, so it is never acted from).
    Tie,
}

impl Preferred {
    pub fn of(play: f64, dock: f64) -> Self {
        if dock > play {
            Preferred::GoToDock
        } else if play > dock {
            Preferred::Play
        } else {
            Preferred::Tie
        }
    }

    /// Per level 0..=6, from the playing rows.
    pub fn per_level(play: &[f64; LEVELS], dock: &[f64; LEVELS]) -> [Preferred; LEVELS] {
        std::array::from_fn(|l| Preferred::of(play[l], dock[l]))
    }

    pub fn label(self) -> &'static str {
        self.into()
    }
}

/// True for the paper's inversion: dock preferred at level 1 and play at every level 2..=6.
pub fn paper_inversion(play: &[f64; LEVELS], dock: &[f64; LEVELS]) -> bool {
    dock[1] > play[1] && (2..LEVELS).all(|l| play[l] > dock[l])
}

/// The zero crossing of Q(play) - Q(dock) between `level` and `level + 1`, linearly interpolated.
pub fn crossing(play: &[f64; LEVELS], dock: &[f64; LEVELS], level: u8) -> Option<f64> {
    let l = level as usize;
    if l + 1 >= LEVELS {
        return None;
    }
    let (a, b) = (play[l] - dock[l], play[l + 1] - dock[l + 1]);
    if a < 0.0 && b >= 0.0 {
        Some(l as f64 + (-a) / (b - a))
    } else {
        None
    }
}

/// Why a decision was taken, in one line: the state, the two Q-values compared, the table's
/// threshold, the rule that set it (if one did), and whether the action was an exploration.
pub fn reason(d: &Decision, threshold: Option<Threshold>) -> String {
    let cmp = if d.q_dock > d.q_play { ">" } else { "<=" };
    let threshold = match threshold {
        Some(Threshold { level, voltage: Some(v), .. }) => {
            format!("learned threshold: go to dock below {v:.2} V (level {level})")
        }
        Some(Threshold { level, voltage: None, .. }) => format!("learned threshold: level {level}"),
        None => "the table never prefers the dock while playing".into(),
    };
    let rule = d.rule.map(|r| format!(" [{}]", r.describe())).unwrap_or_default();
    let explored = if d.explored { " [exploring]" } else { "" };
    format!(
        "level {} ({:.2} V) while {}: Q(go_to_dock) {:.1} {cmp} Q(play) {:.1}; {threshold}{rule}{explored}",
        d.level,
        d.voltage,
        d.mode.label(),
        d.q_dock,
        d.q_play
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crossing_interpolates() {
        let play = [0.0, 10.0, 30.0, 40.0, 50.0, 60.0, 70.0];
        let dock = [0.0, 40.0, 20.0, 10.0, 0.0, 0.0, 0.0];
        // d(1) = -30, d(2) = +10: zero at 1 + 30/40.
        assert_eq!(crossing(&play, &dock, 1), Some(1.75));
        assert_eq!(crossing(&play, &dock, 6), None);
        assert_eq!(crossing(&play, &dock, 2), None);
        assert!(paper_inversion(&play, &dock));
        let mut flat = dock;
        flat[1] = 5.0;
        assert!(!paper_inversion(&play, &flat));
        let p = Preferred::per_level(&play, &dock);
        assert_eq!(p[0], Preferred::Tie);
        assert_eq!(p[1], Preferred::GoToDock);
        assert_eq!(p[2].label(), "play");
    }

    #[test]
    fn threshold_and_reason() {
        let mut t = QTable::new(2 * LEVELS, 2);
        t.set(state_index(Mode::Playing, 1), 1, 5.0);
        t.set(state_index(Mode::Playing, 3), 1, 5.0);
        let th = threshold(&t, &VoltageMap::default()).unwrap();
        assert_eq!((th.level, th.voltage, th.clean), (3, Some(4.8), false));
        let d = Decision {
            action: EnergyAction::GoToDock,
            mode: Mode::Playing,
            level: 1,
            voltage: 4.3,
            q_play: 0.0,
            q_dock: 5.0,
            explored: false,
            rule: None,
        };
        let r = reason(&d, Some(th));
        assert!(r.contains("level 1 (4.30 V) while playing") && r.contains("5.0 > Q(play) 0.0"), "{r}");
        assert!(r.contains("go to dock below 4.80 V (level 3)") && !r.contains("exploring"), "{r}");
        let r = reason(&Decision { explored: true, ..d }, None);
        assert!(r.contains("never prefers the dock") && r.ends_with("[exploring]"), "{r}");
        let r = reason(&Decision { level: 0, rule: Some(crate::energy::Rule::Safety), ..d }, None);
        assert!(r.ends_with("[safety rule: at level 0 always go and charge, not learned]"), "{r}");
    }
}
