//! The energy level on the robot: [`OnlineEnergy`] holds the table, follows readings and the
//! motion state, decides, says why, and (when asked to) keeps learning.
//!
//! Online, a step means what it means in the simulation ([`EnergyEnv`](super::EnergyEnv)):
//! - a play step lasts [`StepClock::step_seconds`] of play (`drain_probability` x the measured
//!   time a level lasts playing; until measured, up to the next level change), or ends sooner at
//!   a level change; reaching level 0 while playing is a depletion, penalised
//!   `-depletion_penalty_per_step x` the steps since the robot left the dock, the steps spent at
//!   level 0 away from the dock included (time spent flat counts), learned once the robot is back
//!   at the dock;
//! - a go-to-dock step lasts from the decision, through the drive, until the robot is docked and
//!   the battery has gained `charge_levels_per_step` levels (or is full; a stay at full lasts a
//!   step's time): one dock reward for the drive and that charge, as in the simulation. Level
//!   changes on the way are not steps, so nothing the drive costs is blamed on go to dock; a
//!   level change on the way is decided again (turning back gives up the step, learning nothing).
//!
//! Two rules outside the learning ([`Rule`]): at level 0 always go and charge, and once docked
//! stay until `on_robot.charge_until`. A rule's decision is flagged in [`Decision::rule`] and
//! its reason, carried out, and never learned from: no Q-update for it.

mod clock;
mod config;
mod decision;
mod step;
#[cfg(test)]
mod tests;

use rand::Rng;

pub use clock::StepClock;
pub use config::OnlineConfig;
pub use decision::{decide, decide_at, Decision, Rule};

use step::{Depletion, StepUnderWay};

use super::analysis::{self, playing_q, Threshold};
use super::{EnergyAction, EnergyConfig, LevelTracker, Mode, LEVELS};
use crate::qtable::QTable;
use crate::table_file::TableFile;
use crate::time::RosTime;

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
    /// Seconds an online step lasts, once measured ([`StepClock`]).
    pub step_seconds: Option<f64>,
    /// The rule that set the decision in force, if one did.
    pub rule: Option<Rule>,
}

/// The energy level on the robot: reads decisions off a table and, when learning online, keeps
/// Q-learning from what happens, in steps that mean what a simulated step means (module doc).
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
    step: Option<StepUnderWay>,
    depleted: Option<Depletion>,
    steps_since_dock: u32,
    /// The battery data is stale: the mode when it went so ([`OnlineEnergy::set_stale`]).
    stale_since_mode: Option<Mode>,
    clock: StepClock,
    /// The time of the latest reading (None: readings come without a clock).
    now: Option<RosTime>,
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
            step: None,
            depleted: None,
            steps_since_dock: 0,
            stale_since_mode: None,
            clock: StepClock::default(),
            now: None,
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

    /// Seconds an online step lasts, once measured.
    pub fn step_seconds(&self) -> Option<f64> {
        self.clock.step_seconds(self.cfg.environment.drain_probability)
    }

    /// The step counter of the depletion penalty: play steps since the robot left the dock, and
    /// steps spent at level 0 away from it.
    pub fn steps_since_dock(&self) -> u32 {
        self.steps_since_dock
    }

    /// A battery reading at ROS time `now` (the caller has checked it is a sane, finite voltage).
    /// A step when the tracked level changed or a step's time is up. A reading that is not a
    /// finite number, or so absurd that the filter would leave the finite numbers, is refused
    /// here too: no step, nothing tracked or learned.
    pub fn reading_at<R: Rng + ?Sized>(&mut self, voltage: f64, now: RosTime, rng: &mut R) -> Option<Step> {
        self.read(voltage, Some(now).filter(|t| t.secs().is_finite()), rng)
    }

    /// A reading without a clock: steps end only at level and mode changes, and time spent at
    /// level 0 is not counted. [`Self::reading_at`] is the robot's.
    pub fn reading<R: Rng + ?Sized>(&mut self, voltage: f64, rng: &mut R) -> Option<Step> {
        self.read(voltage, None, rng)
    }

    fn read<R: Rng + ?Sized>(&mut self, voltage: f64, now: Option<RosTime>, rng: &mut R) -> Option<Step> {
        let filtered = self.tracker.voltage().map_or(voltage, |f| f + self.online.voltage_smoothing * (voltage - f));
        if !(voltage.is_finite() && filtered.is_finite()) {
            return None;
        }
        if let (Some(t), Some(before)) = (now, self.now) {
            if t < before {
                // The clock went back (a restarted bag or sim): no step spans it.
                self.step = None;
                self.clock.interrupt();
                self.depleted = self.depleted.map(|d| Depletion { tick: Some(t), ..d });
            }
        }
        self.now = now;
        let (_, changed) = self.tracker.update(voltage, &self.cfg.voltage_map);
        self.observe(changed, false, rng)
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
        self.tracker.level()?;
        self.observe(false, true, rng)
    }

    /// The battery data went stale (`true`: no valid reading for the node's threshold) or came
    /// back (`false`, before the first fresh reading is handed over). While stale nothing is
    /// decided or learned: the decision in force stays, the step under way is forgotten (no
    /// Q-update spans the gap; a depletion already seen is learned now) and a mode change is
    /// only recorded. Coming back re-decides when the mode changed meanwhile (learning nothing
    /// from the gap); else the next reading decides.
    pub fn set_stale<R: Rng + ?Sized>(&mut self, stale: bool, rng: &mut R) -> Option<Step> {
        if stale == self.is_stale() {
            return None;
        }
        self.step = None;
        self.clock.interrupt();
        if stale {
            self.learn_depletion();
            self.stale_since_mode = Some(self.mode);
            return None;
        }
        let before = self.stale_since_mode.take();
        let level = self.tracker.level()?;
        (before != Some(self.mode)).then(|| self.fresh_step(level, rng))
    }

    pub fn is_stale(&self) -> bool {
        self.stale_since_mode.is_some()
    }

    /// Frozen: exploit only, learn nothing. The step under way is forgotten either way (a
    /// depletion already seen is learned first, when freezing).
    pub fn set_frozen(&mut self, frozen: bool) {
        self.learn_depletion();
        self.frozen = frozen;
        self.step = None;
    }

    /// A new table (re-trained after a reset): learning starts over on it; the decision in force,
    /// the tracked voltage, the mode and the measured step time stay.
    pub fn replace_table(&mut self, table: QTable, episodes: u64) {
        self.table = table;
        self.episodes = episodes;
        self.updates = 0;
        self.step = None;
        self.depleted = None;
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
            step_seconds: self.step_seconds(),
            rule: self.decision.and_then(|d| d.rule),
        }
    }
}
