//! The energy level on the robot: the greedy decision for a live voltage, the voltage tracker
//! that keeps the level from flickering, and [`OnlineEnergy`], which holds the table, follows
//! readings and the motion state, decides, says why, and (when asked to) keeps learning.

use rand::Rng;
use serde::{Deserialize, Serialize};

use super::analysis::{self, playing_q, Threshold};
use super::{state_index, EnergyAction, EnergyConfig, LevelTracker, Mode, VoltageMap, LEVELS};
use crate::config::{check_range, ConfigError, Validate};
use crate::qtable::QTable;
use crate::table_file::TableFile;
use crate::time::RosTime;

/// A decision read off a learned table, with what it was read from.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Decision {
    pub action: EnergyAction,
    pub mode: Mode,
    pub level: u8,
    pub voltage: f64,
    pub q_play: f64,
    pub q_dock: f64,
    /// The action is an exploration (learning online), not the table's preference.
    pub explored: bool,
    /// The action was set by a rule outside the learning, not read off the table.
    pub rule: Option<Rule>,
}

/// A rule outside the learning that set a decision.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Rule {
    /// At the lowest level, always go and charge.
    Safety,
}

/// The runtime policy: the greedy action for a live voltage (already checked to be a sane,
/// finite reading) and the robot's motion state.
pub fn decide(table: &QTable, map: &VoltageMap, voltage: f64, mode: Mode) -> Decision {
    let level = map.level(voltage);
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

/// How the energy level runs on the robot (battery_learner's private params of these names).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OnlineConfig {
    /// Keep Q-learning from what happens on the robot; off, the table is only read.
    pub learn_online: bool,
    /// Exploration rate while learning online, [0, 1] (0: greedy).
    pub online_epsilon: f64,
    /// Weight of a new reading in the voltage filter, (0, 1] (1: no filtering).
    pub voltage_smoothing: f64,
    /// Volts the filtered voltage must pass a level boundary by before the level changes, [0, 1].
    pub voltage_hysteresis: f64,
}

impl Default for OnlineConfig {
    fn default() -> Self {
        OnlineConfig { learn_online: false, online_epsilon: 0.05, voltage_smoothing: 0.2, voltage_hysteresis: 0.02 }
    }
}

impl Validate for OnlineConfig {
    fn validate(&self, p: &str) -> Result<(), ConfigError> {
        check_range(p, "online_epsilon", self.online_epsilon, 0.0, 1.0, false)?;
        check_range(p, "voltage_smoothing", self.voltage_smoothing, 0.0, 1.0, true)?;
        check_range(p, "voltage_hysteresis", self.voltage_hysteresis, 0.0, 1.0, false)
    }
}

/// What one change of the observed state led to.
#[derive(Debug, Clone, PartialEq)]
pub struct Step {
    pub decision: Decision,
    /// The action differs from the one in force before (or is the first).
    pub changed: bool,
    /// [`analysis::reason`] for the decision.
    pub reason: String,
}

/// Everything the battery learner reports about itself.
#[derive(Debug, Clone, PartialEq)]
pub struct OnlineStatus {
    pub mode: Mode,
    pub level: Option<u8>,
    pub voltage: Option<f64>,
    pub action: Option<EnergyAction>,
    pub q_play: [f64; LEVELS],
    pub q_dock: [f64; LEVELS],
    pub threshold: Option<Threshold>,
    /// The exploration rate in force (0 unless learning).
    pub epsilon: f64,
    pub episodes: u64,
    pub updates: u64,
    pub learning: bool,
    pub frozen: bool,
}

/// The energy level on the robot: reads decisions off a table and, when learning online, keeps
/// Q-learning from what happens. A step is a change of the observed state (mode or level).
/// Frozen, it only exploits; it learns only when `learn_online` is set and it is not frozen.
#[derive(Debug, Clone)]
pub struct OnlineEnergy {
    table: QTable,
    cfg: EnergyConfig,
    online: OnlineConfig,
    tracker: LevelTracker,
    mode: Mode,
    frozen: bool,
    decision: Option<Decision>,
    updates: u64,
    episodes: u64,
    /// The step under way: the state it was taken from and the action.
    last: Option<(usize, EnergyAction)>,
    steps_since_dock: u32,
    /// The battery data is stale: the mode when it went so ([`OnlineEnergy::set_stale`]).
    stale_since_mode: Option<Mode>,
}

impl OnlineEnergy {
    /// A learner on `table` (learned over `episodes` episodes so far), playing, with no reading yet.
    pub fn new(table: QTable, cfg: EnergyConfig, online: OnlineConfig, episodes: u64) -> Self {
        let tracker = LevelTracker::new(online.voltage_smoothing, online.voltage_hysteresis);
        OnlineEnergy {
            table,
            cfg,
            online,
            tracker,
            mode: Mode::Playing,
            frozen: false,
            decision: None,
            updates: 0,
            episodes,
            last: None,
            steps_since_dock: 0,
            stale_since_mode: None,
        }
    }

    pub fn table(&self) -> &QTable {
        &self.table
    }

    pub fn config(&self) -> &EnergyConfig {
        &self.cfg
    }

    pub fn online_config(&self) -> &OnlineConfig {
        &self.online
    }

    pub fn episodes(&self) -> u64 {
        self.episodes
    }

    /// Q-updates made online since start (or the last [`Self::replace_table`]).
    pub fn updates(&self) -> u64 {
        self.updates
    }

    pub fn decision(&self) -> Option<&Decision> {
        self.decision.as_ref()
    }

    pub fn is_frozen(&self) -> bool {
        self.frozen
    }

    /// Learning now: `learn_online` and not frozen.
    pub fn learning(&self) -> bool {
        self.online.learn_online && !self.frozen
    }

    pub fn threshold(&self) -> Option<Threshold> {
        analysis::threshold(&self.table, &self.cfg.voltage_map)
    }

    /// A battery reading (the caller has checked it is a sane, finite voltage). A step when the
    /// tracked level changed. A reading that is not a finite number, or so absurd that the filter
    /// would leave the finite numbers, is refused here too: no step, nothing tracked or learned.
    pub fn reading_at<R: Rng + ?Sized>(&mut self, voltage: f64, _now: RosTime, rng: &mut R) -> Option<Step> {
        self.reading(voltage, rng)
    }

    pub fn reading<R: Rng + ?Sized>(&mut self, voltage: f64, rng: &mut R) -> Option<Step> {
        let filtered = self.tracker.voltage().map_or(voltage, |f| f + self.online.voltage_smoothing * (voltage - f));
        if !(voltage.is_finite() && filtered.is_finite()) {
            return None;
        }
        let (level, changed) = self.tracker.update(voltage, &self.cfg.voltage_map);
        changed.then(|| self.step(level, rng))
    }

    /// The robot's motion state. A step when the mode changed and a level is known (and the
    /// battery data is not stale: then the mode is only recorded).
    pub fn set_mode<R: Rng + ?Sized>(&mut self, mode: Mode, rng: &mut R) -> Option<Step> {
        if mode == self.mode {
            return None;
        }
        self.mode = mode;
        if self.is_stale() {
            return None;
        }
        let level = self.tracker.level()?;
        Some(self.step(level, rng))
    }

    /// The battery data went stale (`true`: no valid reading for the node's threshold) or came
    /// back (`false`, before the first fresh reading is handed over). While stale nothing is
    /// decided or learned: the decision in force stays, the step under way is forgotten (no
    /// Q-update spans the gap) and a mode change is only recorded. Coming back re-decides when
    /// the mode changed meanwhile (learning nothing from the gap); else the next reading decides.
    pub fn set_stale<R: Rng + ?Sized>(&mut self, stale: bool, rng: &mut R) -> Option<Step> {
        if stale == self.is_stale() {
            return None;
        }
        self.last = None;
        if stale {
            self.stale_since_mode = Some(self.mode);
            return None;
        }
        let before = self.stale_since_mode.take();
        let level = self.tracker.level()?;
        (before != Some(self.mode)).then(|| self.step(level, rng))
    }

    pub fn is_stale(&self) -> bool {
        self.stale_since_mode.is_some()
    }

    /// Frozen: exploit only, learn nothing. The step under way is forgotten either way.
    pub fn set_frozen(&mut self, frozen: bool) {
        self.frozen = frozen;
        self.last = None;
    }

    /// A new table (re-trained after a reset): learning starts over on it; the decision in force,
    /// the tracked voltage and the mode stay.
    pub fn replace_table(&mut self, table: QTable, episodes: u64) {
        self.table = table;
        self.episodes = episodes;
        self.updates = 0;
        self.last = None;
        self.steps_since_dock = 0;
    }

    /// The file form of the table, with the online epsilon and the seed it was trained from.
    pub fn table_file(&self, seed: u64) -> TableFile {
        super::table_file(&self.cfg, &self.table, self.episodes, self.online.online_epsilon, seed)
    }

    pub fn status(&self) -> OnlineStatus {
        let (q_play, q_dock) = playing_q(&self.table);
        OnlineStatus {
            mode: self.mode,
            level: self.tracker.level(),
            voltage: self.tracker.voltage(),
            action: self.decision.map(|d| d.action),
            q_play,
            q_dock,
            threshold: self.threshold(),
            epsilon: if self.learning() { self.online.online_epsilon } else { 0.0 },
            episodes: self.episodes,
            updates: self.updates,
            learning: self.learning(),
            frozen: self.frozen,
        }
    }

    /// The observed state changed: learn (if learning online) and decide.
    fn step<R: Rng + ?Sized>(&mut self, level: u8, rng: &mut R) -> Step {
        let voltage = self.tracker.voltage().unwrap_or(f64::NAN);
        let d = self.observe(self.mode, level, voltage, rng);
        // map_or, not is_none_or: that needs Rust 1.82 and the MSRV is 1.80.
        let changed = self.decision.map_or(true, |old| old.action != d.action);
        self.decision = Some(d);
        Step { decision: d, changed, reason: analysis::reason(&d, self.threshold()) }
    }

    /// The robot is now in (mode, level): learn from the step that led here (when learning),
    /// then decide.
    fn observe<R: Rng + ?Sized>(&mut self, mode: Mode, level: u8, voltage: f64, rng: &mut R) -> Decision {
        let learning = self.learning();
        let s = state_index(mode, level);
        let e = &self.cfg.environment;
        let depleted = mode == Mode::Playing && level == 0;
        if mode == Mode::Charging {
            self.steps_since_dock = 0;
        }
        if let Some((prev, action)) = self.last.take() {
            if learning {
                let reward = if depleted {
                    -e.depletion_penalty_per_step * self.steps_since_dock.max(1) as f64
                } else {
                    match action {
                        EnergyAction::Play => e.play_reward,
                        EnergyAction::GoToDock => e.dock_reward,
                    }
                };
                let l = &self.cfg.learning;
                self.table.update(prev, action as usize, reward, (!depleted).then_some(s), l.learning_rate, l.discount);
                self.updates += 1;
            }
        }
        if mode == Mode::Playing {
            self.steps_since_dock += 1;
        }
        if depleted {
            self.episodes += 1;
            self.steps_since_dock = 0;
        }
        let mut d = decide(&self.table, &self.cfg.voltage_map, voltage, mode);
        d.level = level;
        // A state the table has no preference in (never visited in training, e.g. charging at
        // level 1 when the dock restores two levels a step) keeps the decision in force.
        if d.q_play == d.q_dock {
            if let Some(previous) = self.decision {
                d.action = previous.action;
            }
        }
        if learning {
            // Explore with online_epsilon, drawing as EpsilonGreedy::choose does; otherwise keep the
            // greedy decision above, tie rule included. (Argmax picks play at a tie: learning online,
            // the robot left the dock at once at level 1, never charged, and learned that the dock
            // is worth less each time, until it ran flat; found by scripts/soak.sh.)
            if rng.gen::<f64>() < self.online.online_epsilon {
                d.action = EnergyAction::from_index(rng.gen_range(0..2));
            }
            d.explored = (d.action == EnergyAction::GoToDock) != (d.q_dock > d.q_play);
        }
        if !depleted {
            self.last = Some((s, d.action));
        }
        d
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::energy::train;
    use rand::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

    /// Every reading its own level (no filter, no hysteresis).
    fn online(learn_online: bool, online_epsilon: f64) -> OnlineConfig {
        OnlineConfig { learn_online, online_epsilon, voltage_smoothing: 1.0, voltage_hysteresis: 0.0 }
    }

    fn blank(cfg: OnlineConfig) -> OnlineEnergy {
        OnlineEnergy::new(QTable::new(2 * LEVELS, 2), EnergyConfig::default(), cfg, 0)
    }

    #[test]
    fn decision_reads_the_table() {
        let mut t = QTable::new(2 * LEVELS, 2);
        t.set(state_index(Mode::Playing, 1), 1, 5.0);
        let m = VoltageMap::default();
        let d = decide(&t, &m, 4.3, Mode::Playing);
        assert_eq!((d.action, d.level, d.q_dock, d.explored), (EnergyAction::GoToDock, 1, 5.0, false));
        assert_eq!(decide(&t, &m, 4.5, Mode::Playing).action, EnergyAction::Play);
    }

    #[test]
    fn online_learning_updates_from_observed_steps() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(0);
        let mut o = blank(online(true, 0.0));
        let s = o.reading(4.5, &mut rng).expect("the first reading is a step");
        assert_eq!((s.decision.action, s.decision.level, s.changed), (EnergyAction::Play, 2, true));
        assert!(o.reading(4.55, &mut rng).is_none(), "the same level is no step");
        let s = o.reading(4.3, &mut rng).unwrap();
        assert!(!s.changed);
        // Q(playing/2, play) += 0.1 * (100 + 0.9 * 0 - 0)
        assert_eq!(o.table().get(state_index(Mode::Playing, 2), 0), 10.0);
        o.reading(4.1, &mut rng).unwrap();
        // Depleted after 2 playing steps: penalty -200, terminal.
        assert_eq!(o.table().get(state_index(Mode::Playing, 1), 0), -20.0);
        assert_eq!((o.updates(), o.episodes()), (2, 1));
        let st = o.status();
        assert!(st.learning && !st.frozen && st.epsilon == 0.0 && st.level == Some(0));
        // Frozen: exploit only, learn nothing.
        o.set_frozen(true);
        for v in [4.5, 4.3, 4.5, 5.3] {
            o.reading(v, &mut rng).unwrap();
        }
        assert_eq!(o.updates(), 2);
        assert!(!o.status().learning && o.status().frozen);
        // Learning off: nothing either.
        let mut off = blank(online(false, 0.5));
        for v in [4.5, 4.3, 4.5, 4.3] {
            off.reading(v, &mut rng).unwrap();
        }
        assert_eq!((off.updates(), off.status().epsilon), (0, 0.0));
    }

    #[test]
    fn unlearned_states_keep_the_decision_in_force() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(0);
        let trained = train(&EnergyConfig::default(), &mut rng).table;
        let mut o = OnlineEnergy::new(trained, EnergyConfig::default(), online(false, 0.0), 200);
        let s = o.reading(4.3, &mut rng).unwrap();
        assert_eq!((s.decision.action, s.changed), (EnergyAction::GoToDock, true));
        assert!(s.reason.contains("level 1 (4.30 V) while playing"), "{}", s.reason);
        assert!(s.reason.contains("go to dock below 4.40 V"), "{}", s.reason);
        // Arriving at the dock at level 1: a state training never visits.
        let s = o.set_mode(Mode::Charging, &mut rng).unwrap();
        assert_eq!((s.decision.action, s.changed), (EnergyAction::GoToDock, false));
        assert!(o.set_mode(Mode::Charging, &mut rng).is_none());
        assert_eq!(o.reading(4.5, &mut rng).unwrap().decision.action, EnergyAction::GoToDock);
        let s = o.reading(5.3, &mut rng).unwrap();
        assert_eq!((s.decision.action, s.changed), (EnergyAction::Play, true));
        assert_eq!(o.status().action, Some(EnergyAction::Play));
        // A new table keeps the decision in force and starts counting again.
        o.replace_table(QTable::new(2 * LEVELS, 2), 0);
        assert_eq!((o.episodes(), o.updates(), o.threshold()), (0, 0, None));
        assert_eq!(o.decision().map(|d| d.action), Some(EnergyAction::Play));
    }

    #[test]
    fn unlearned_states_keep_the_decision_in_force_while_learning_online() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(0);
        let trained = train(&EnergyConfig::default(), &mut rng).table;
        let mut o = OnlineEnergy::new(trained, EnergyConfig::default(), online(true, 0.0), 200);
        assert_eq!(o.reading(4.3, &mut rng).unwrap().decision.action, EnergyAction::GoToDock);
        // Docked at level 1 (never visited in training: Q ties at 0): the robot stays to charge.
        let s = o.set_mode(Mode::Charging, &mut rng).unwrap();
        assert_eq!(s.decision.action, EnergyAction::GoToDock, "{}", s.reason);
        assert_eq!(o.reading(4.5, &mut rng).unwrap().decision.action, EnergyAction::GoToDock);
        assert_eq!(o.reading(5.3, &mut rng).unwrap().decision.action, EnergyAction::Play);
    }

    #[test]
    fn explorations_are_marked() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
        let trained = train(&EnergyConfig::default(), &mut rng).table;
        let mut o = OnlineEnergy::new(trained, EnergyConfig::default(), online(true, 1.0), 200);
        let mut explored = 0;
        for i in 0..200 {
            let v = if i % 2 == 0 { 5.3 } else { 4.5 };
            let s = o.reading(v, &mut rng).unwrap();
            let d = s.decision;
            assert_eq!(d.explored, (d.action == EnergyAction::GoToDock) != (d.q_dock > d.q_play));
            assert_eq!(d.explored, s.reason.ends_with("[exploring]"), "{}", s.reason);
            explored += usize::from(d.explored);
        }
        assert!((50..150).contains(&explored), "{explored} of 200 random actions against the table");
    }

    #[test]
    fn a_kept_tie_is_not_an_exploration_regression() {
        // "[exploring]" was printed when a tie kept go_to_dock: explored was read off the Q-values
        // ((dock) != (q_dock > q_play)), not off the random draw.
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(0);
        let mut t = QTable::new(2 * LEVELS, 2);
        t.set(state_index(Mode::Playing, 2), 1, 5.0);
        let mut o = OnlineEnergy::new(t, EnergyConfig::default(), online(true, 0.0), 0);
        let s = o.reading(4.5, &mut rng).unwrap();
        assert_eq!((s.decision.action, s.decision.explored), (EnergyAction::GoToDock, false));
        // playing/3 ties at 0: the decision in force (go to dock) is kept, not explored.
        let s = o.reading(4.7, &mut rng).unwrap();
        assert_eq!(s.decision.action, EnergyAction::GoToDock, "{}", s.reason);
        assert!(!s.decision.explored && !s.reason.contains("[exploring]"), "{}", s.reason);
    }

    #[test]
    fn config_is_checked() {
        assert_eq!(OnlineConfig::default().validate(""), Ok(()));
        let bad = [
            (OnlineConfig { online_epsilon: 1.5, ..Default::default() }, "online_epsilon"),
            (OnlineConfig { online_epsilon: f64::NAN, ..Default::default() }, "online_epsilon"),
            (OnlineConfig { voltage_smoothing: 0.0, ..Default::default() }, "voltage_smoothing"),
            (OnlineConfig { voltage_hysteresis: -0.1, ..Default::default() }, "voltage_hysteresis"),
        ];
        for (cfg, key) in bad {
            assert_eq!(cfg.validate("").unwrap_err().key, key, "{cfg:?}");
        }
    }
}
