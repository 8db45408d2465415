//! A decision and the rules outside the learning that can set one.

use serde::Serialize;

use super::super::{state_index, EnergyAction, Mode, VoltageMap};
use crate::qtable::QTable;

/// A decision read off a learned table, with what it was read from.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Decision {
    pub action: EnergyAction,
    pub mode: Mode,
    pub level: u8,
    pub voltage: f64,
    pub q_play: f64,
    pub q_dock: f64,
    /// The action is an exploration (learning online): a random draw chose it against the
    /// action the table (or, at a tie, the decision in force) gave.
    pub explored: bool,
    /// The action was set by a rule outside the learning, not read off the table; such a step
    /// is carried out but never learned from.
    pub rule: Option<Rule>,
}

/// A rule outside the learning that sets a decision.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Rule {
    /// At the lowest level (0), always go and charge (and stay docked).
    Safety,
    /// Docked below `on_robot.charge_until`: stay and charge.
    ChargeUntil { until: u8 },
}

impl Rule {
    /// The rule in force in (mode, level), if any: both set go to dock.
    pub fn at(mode: Mode, level: u8, charge_until: u8) -> Option<Rule> {
        if level == 0 {
            Some(Rule::Safety)
        } else if mode == Mode::Charging && level < charge_until {
            Some(Rule::ChargeUntil { until: charge_until })
        } else {
            None
        }
    }

    /// How a log says it.
    pub fn describe(self) -> String {
        match self {
            Rule::Safety => "safety rule: at level 0 always go and charge, not learned".into(),
            Rule::ChargeUntil { until } => format!("rule: charging until level {until}, not learned"),
        }
    }
}

/// The runtime policy: the greedy action for a live voltage (already checked to be a sane,
/// finite reading) and the robot's motion state. No rule is applied here.
pub fn decide(table: &QTable, map: &VoltageMap, voltage: f64, mode: Mode) -> Decision {
    decide_at(table, mode, map.level(voltage), voltage)
}

/// The greedy decision in state (`mode`, `level`), reporting `voltage`: `level` is the one the
/// caller tracks (after hysteresis, which may differ from the one `voltage` alone maps to).
pub fn decide_at(table: &QTable, mode: Mode, level: u8, voltage: f64) -> Decision {
    let s = state_index(mode, level);
    let row = table.row(s);
    Decision {
        action: EnergyAction::from_index(table.greedy(s)),
        mode,
        level,
        voltage,
        q_play: row[EnergyAction::Play as usize],
        q_dock: row[EnergyAction::GoToDock as usize],
        explored: false,
        rule: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rules_hold_at_level_0_and_on_the_dock_below_charge_until() {
        assert_eq!(Rule::at(Mode::Playing, 0, 6), Some(Rule::Safety));
        assert_eq!(Rule::at(Mode::Charging, 0, 6), Some(Rule::Safety));
        assert_eq!(Rule::at(Mode::Playing, 1, 6), None);
        assert_eq!(Rule::at(Mode::Charging, 5, 6), Some(Rule::ChargeUntil { until: 6 }));
        assert_eq!(Rule::at(Mode::Charging, 6, 6), None);
        assert_eq!(Rule::at(Mode::Charging, 3, 3), None);
        assert!(Rule::Safety.describe().contains("safety"));
    }
}
