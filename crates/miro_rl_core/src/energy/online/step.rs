//! The step machine of [`OnlineEnergy`]: when a step ends, what is learned from it, and the
//! next decision (the module doc of [`super`] says what a step is).

use rand::Rng;

use super::{analysis, decide_at, Decision, OnlineEnergy, Rule, Step};
use crate::energy::{state_index, EnergyAction, Mode, MAX_LEVEL};
use crate::time::RosTime;

/// The step under way: taken in (mode, level) with `action`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct StepUnderWay {
    pub(super) mode: Mode,
    pub(super) level: u8,
    pub(super) action: EnergyAction,
    /// Set by a rule: carried out, never learned.
    pub(super) rule: Option<Rule>,
    pub(super) explored: bool,
    pub(super) started: Option<RosTime>,
    /// The robot has been in the mode the action leads to (playing for play, charging for go to
    /// dock) during the step; leaving it again gives the step up.
    pub(super) arrived: bool,
}

impl StepUnderWay {
    fn state(&self) -> usize {
        state_index(self.mode, self.level)
    }
}

/// How an observation bears on the step under way.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Ending {
    /// The step goes on.
    Continue,
    /// The step is complete: learn from it, then decide.
    Complete,
    /// The step was given up (or is a rule's): decide afresh, learning nothing.
    Decide,
    /// On the way to the dock, the level changed: decide again, keeping the step if the action stays.
    Reconsider,
}

/// A depletion not yet learned: the play step that ran the battery to level 0, and the last
/// time a step of time spent at level 0 was counted.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Depletion {
    pub(super) state: usize,
    pub(super) tick: Option<RosTime>,
}

impl OnlineEnergy {
    /// The observed state changed (`level_changed`, `mode_changed`), or time went by.
    pub(super) fn observe<R: Rng + ?Sized>(
        &mut self,
        level_changed: bool,
        mode_changed: bool,
        rng: &mut R,
    ) -> Option<Step> {
        let level = self.tracker.level()?;
        let (mode, now) = (self.mode, self.now);
        let playing = self.step.is_some_and(|s| s.action == EnergyAction::Play && s.arrived) && !mode_changed;
        let voltage = self.tracker.voltage().unwrap_or(f64::NAN);
        self.clock.observe(playing && mode == Mode::Playing, level, voltage, now, &self.cfg.voltage_map);
        if mode == Mode::Charging || level > 0 {
            // Back at the dock (or the battery back above level 0): the depletion is learned,
            // with every step counted until now.
            self.learn_depletion();
        } else {
            self.count_flat_steps(now);
        }
        if mode == Mode::Charging {
            self.steps_since_dock = 0;
        }
        let Some(mut st) = self.step else {
            return Some(self.fresh_step(level, rng));
        };
        let ending = self.ending(&mut st, level_changed, mode_changed);
        self.step = Some(st);
        match ending {
            Ending::Continue => (level_changed || mode_changed).then(|| self.go_on(&st, level)),
            Ending::Complete => {
                self.learn_step(&st, level);
                Some(self.fresh_step(level, rng))
            }
            Ending::Decide => Some(self.fresh_step(level, rng)),
            Ending::Reconsider => {
                let d = self.choose(level, rng);
                if d.action != st.action {
                    self.start(d);
                }
                Some(self.announce(d))
            }
        }
    }

    /// Whether the step under way ends with this observation; records an arrival.
    fn ending(&self, st: &mut StepUnderWay, level_changed: bool, mode_changed: bool) -> Ending {
        let (mode, level) = (self.mode, self.tracker.level().unwrap_or(0));
        let time_up = match (st.started, self.now, self.step_seconds()) {
            (Some(t0), Some(t), Some(d)) => t - t0 >= d,
            _ => false,
        };
        let expected = match st.action {
            EnergyAction::Play => Mode::Playing,
            EnergyAction::GoToDock => Mode::Charging,
        };
        let left = st.arrived && mode != expected;
        st.arrived |= mode == expected;
        if st.rule.is_some() {
            return if level_changed || mode_changed || time_up { Ending::Decide } else { Ending::Continue };
        }
        if left {
            return Ending::Decide;
        }
        if st.action == EnergyAction::Play && level == 0 && mode == Mode::Charging {
            // Still on the dock, not yet off to play, and at level 0: the safety rule decides.
            return Ending::Decide;
        }
        match st.action {
            EnergyAction::Play if mode == Mode::Playing && (level_changed || time_up) => Ending::Complete,
            EnergyAction::Play => Ending::Continue,
            EnergyAction::GoToDock if mode == Mode::Charging => {
                let target = (st.level + self.cfg.environment.charge_levels_per_step).min(MAX_LEVEL);
                let complete = level >= target && (target > st.level || time_up);
                if complete {
                    Ending::Complete
                } else {
                    Ending::Continue
                }
            }
            EnergyAction::GoToDock if level_changed => Ending::Reconsider,
            EnergyAction::GoToDock => Ending::Continue,
        }
    }

    /// Learns from a completed step (when learning): the play or dock reward, or, reaching level
    /// 0 while playing, a depletion to learn once the robot is back at the dock.
    fn learn_step(&mut self, st: &StepUnderWay, level: u8) {
        let s = state_index(self.mode, level);
        if st.action == EnergyAction::Play {
            self.steps_since_dock = self.steps_since_dock.saturating_add(1);
            if self.mode == Mode::Playing && level == 0 {
                if self.learning() {
                    self.depleted = Some(Depletion { state: st.state(), tick: self.now });
                }
                return;
            }
        }
        if self.learning() {
            let e = &self.cfg.environment;
            let reward = match st.action {
                EnergyAction::Play => e.play_reward,
                EnergyAction::GoToDock => e.dock_reward,
            };
            let l = &self.cfg.learning;
            self.table.update(st.state(), st.action as usize, reward, Some(s), l.learning_rate, l.discount);
            self.updates += 1;
        }
    }

    /// Counts the steps of time spent at level 0 away from the dock into the depletion penalty.
    fn count_flat_steps(&mut self, now: Option<RosTime>) {
        let step = self.step_seconds();
        let Some(d) = self.depleted.as_mut() else { return };
        match (d.tick, now, step) {
            (Some(tick), Some(now), Some(step)) => {
                let n = ((now - tick) / step).floor().clamp(0.0, 1e6);
                self.steps_since_dock = self.steps_since_dock.saturating_add(n as u32);
                d.tick = Some(tick + n * step);
            }
            (None, Some(now), _) => d.tick = Some(now),
            _ => {}
        }
    }

    /// Learns the depletion seen, if any: terminal, `-depletion_penalty_per_step x` the steps
    /// counted since the robot left the dock.
    pub(super) fn learn_depletion(&mut self) {
        let Some(d) = self.depleted.take() else { return };
        if self.learning() {
            let reward = -self.cfg.environment.depletion_penalty_per_step * self.steps_since_dock.max(1) as f64;
            let l = &self.cfg.learning;
            self.table.update(d.state, EnergyAction::Play as usize, reward, None, l.learning_rate, l.discount);
            self.updates += 1;
            self.episodes += 1;
        }
    }

    /// A new step from the current state: decide and start it.
    pub(super) fn fresh_step<R: Rng + ?Sized>(&mut self, level: u8, rng: &mut R) -> Step {
        let d = self.choose(level, rng);
        self.start(d);
        self.announce(d)
    }

    fn start(&mut self, d: Decision) {
        let arrived = (d.action == EnergyAction::GoToDock) == (self.mode == Mode::Charging);
        self.step = Some(StepUnderWay {
            mode: self.mode,
            level: d.level,
            action: d.action,
            rule: d.rule,
            explored: d.explored,
            started: self.now,
            arrived,
        });
    }

    /// The decision in force, read again in the current state, while its step goes on.
    fn go_on(&mut self, st: &StepUnderWay, level: u8) -> Step {
        let mut d = self.read_table(level);
        d.action = st.action;
        d.rule = match st.action {
            EnergyAction::GoToDock => Rule::at(self.mode, level, self.cfg.on_robot.charge_until).or(st.rule),
            EnergyAction::Play => None,
        };
        // Once a rule holds, the rule keeps the action, whatever chose it.
        d.explored = st.explored && d.rule.is_none();
        self.announce(d)
    }

    /// The table's decision in the current state, before rules and exploration.
    /// At the tracker's `level` (after hysteresis), which may differ from the one the voltage
    /// alone maps to: the Q-values are that level's row.
    fn read_table(&self, level: u8) -> Decision {
        decide_at(&self.table, self.mode, level, self.tracker.voltage().unwrap_or(f64::NAN))
    }

    /// Decides in the current state: a rule if one holds, else the table (a tie keeps the
    /// decision in force), explored with `online_epsilon` when learning.
    fn choose<R: Rng + ?Sized>(&self, level: u8, rng: &mut R) -> Decision {
        let mut d = self.read_table(level);
        if let Some(rule) = Rule::at(self.mode, level, self.cfg.on_robot.charge_until) {
            d.action = EnergyAction::GoToDock;
            d.rule = Some(rule);
            return d;
        }
        // A state the table has no preference in keeps the decision in force (unless a rule set
        // it: a rule's action is not carried past the rule).
        if d.q_play == d.q_dock {
            if let Some(previous) = self.decision.filter(|p| p.rule.is_none()) {
                d.action = previous.action;
            }
        }
        if self.learning() {
            // Explore with online_epsilon, drawing as EpsilonGreedy::choose does. Explored means
            // the draw changed the action (not: the action goes against the Q-values, which at a
            // kept tie printed "[exploring]" for a decision no draw had made).
            if rng.gen::<f64>() < self.online.online_epsilon {
                let drawn = EnergyAction::from_index(rng.gen_range(0..2));
                d.explored = drawn != d.action;
                d.action = drawn;
            }
        }
        d
    }

    /// Makes `d` the decision in force.
    fn announce(&mut self, d: Decision) -> Step {
        // map_or, not is_none_or: that needs Rust 1.82 and the MSRV is 1.80.
        let changed = self.decision.is_none_or(|old| old.action != d.action);
        self.decision = Some(d);
        Step { decision: d, changed, reason: analysis::reason(&d, self.threshold()) }
    }
}
