//! The energy level (paper Sec. 4.1): epsilon-greedy Q-learning over (playing | charging) x
//! battery level 6..0, actions play / go to dock, trained in a simulated environment.

use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::config::{check_finite, check_range, join, ConfigError, Validate};
use crate::policy::EpsilonGreedy;
use crate::qtable::QTable;
use crate::table_file::{TableFile, TableKind};

/// Battery levels 0 (nearly empty) ..= 6 (full).
pub const LEVELS: usize = 7;
pub const MAX_LEVEL: u8 = 6;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    Playing = 0,
    Charging = 1,
}

impl Mode {
    pub const ALL: [Mode; 2] = [Mode::Playing, Mode::Charging];

    pub fn label(self) -> &'static str {
        match self {
            Mode::Playing => "playing",
            Mode::Charging => "charging",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EnergyAction {
    Play = 0,
    GoToDock = 1,
}

impl EnergyAction {
    pub const ALL: [EnergyAction; 2] = [EnergyAction::Play, EnergyAction::GoToDock];

    pub fn from_index(i: usize) -> Self {
        Self::ALL[i]
    }

    pub fn label(self) -> &'static str {
        match self {
            EnergyAction::Play => "play",
            EnergyAction::GoToDock => "go_to_dock",
        }
    }
}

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

/// Q-learning hyper-parameters; the defaults are the paper's.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LearningParams {
    pub learning_rate: f64,
    pub discount: f64,
    pub initial_epsilon: f64,
    pub epsilon_decay: f64,
    pub max_steps: u32,
    pub episodes: u32,
}

impl Default for LearningParams {
    fn default() -> Self {
        LearningParams {
            learning_rate: 0.1,
            discount: 0.9,
            initial_epsilon: 0.3,
            epsilon_decay: 0.99,
            max_steps: 500,
            episodes: 200,
        }
    }
}

impl Validate for LearningParams {
    fn validate(&self, p: &str) -> Result<(), ConfigError> {
        check_range(p, "learning_rate", self.learning_rate, 0.0, 1.0, true)?;
        check_range(p, "discount", self.discount, 0.0, 1.0, false)?;
        check_range(p, "initial_epsilon", self.initial_epsilon, 0.0, 1.0, false)?;
        check_range(p, "epsilon_decay", self.epsilon_decay, 0.0, 1.0, true)?;
        if self.max_steps == 0 {
            return Err(ConfigError::new(join(p, "max_steps"), "must be at least 1"));
        }
        if self.episodes == 0 {
            return Err(ConfigError::new(join(p, "episodes"), "must be at least 1"));
        }
        Ok(())
    }
}

/// The simulated environment. Rewards are the paper's; the paper is silent on how fast playing
/// drains the battery and how fast the dock refills it, so those two are ours (see README).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EnvironmentParams {
    /// Reward for choosing play (paper: +100).
    pub play_reward: f64,
    /// Reward for choosing go to dock (paper: -100).
    pub dock_reward: f64,
    /// On depletion the reward is `-depletion_penalty_per_step x steps since the robot last left
    /// the dock` (paper: 100).
    pub depletion_penalty_per_step: f64,
    /// Probability that one play step drops the battery by one level (ours: 0.2, so a level
    /// lasts 5 steps on average and a full pack about 30).
    pub drain_probability: f64,
    /// Levels one step at the dock restores, capped at 6 (ours: 2).
    pub charge_levels_per_step: u8,
}

impl Default for EnvironmentParams {
    fn default() -> Self {
        EnvironmentParams {
            play_reward: 100.0,
            dock_reward: -100.0,
            depletion_penalty_per_step: 100.0,
            drain_probability: 0.2,
            charge_levels_per_step: 2,
        }
    }
}

impl Validate for EnvironmentParams {
    fn validate(&self, p: &str) -> Result<(), ConfigError> {
        check_finite(p, "play_reward", self.play_reward)?;
        check_finite(p, "dock_reward", self.dock_reward)?;
        check_range(p, "depletion_penalty_per_step", self.depletion_penalty_per_step, 0.0, f64::MAX, false)?;
        check_range(p, "drain_probability", self.drain_probability, 0.0, 1.0, true)?;
        if !(1..=MAX_LEVEL).contains(&self.charge_levels_per_step) {
            return Err(ConfigError::new(
                join(p, "charge_levels_per_step"),
                format!("{} is outside [1, {MAX_LEVEL}]", self.charge_levels_per_step),
            ));
        }
        Ok(())
    }
}

/// Maps a battery voltage to a level: `level_min_voltage[i]` is the lowest voltage of level
/// `i + 1`; below the first entry is level 0. The defaults suit MiRo-E's 4.8 V (4-cell NiMH)
/// pack: level 6 from 5.2 V (a fresh charge reads 5.2-5.6 V), 0.2 V a level, level 1 from
/// 4.2 V (1.05 V a cell, the usual NiMH cut-off). The boundary between levels 1 and 2, where the
/// paper's Q-values invert, is then 4.4 V, the paper's threshold.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VoltageMap {
    pub level_min_voltage: Vec<f64>,
}

impl Default for VoltageMap {
    fn default() -> Self {
        VoltageMap { level_min_voltage: vec![4.2, 4.4, 4.6, 4.8, 5.0, 5.2] }
    }
}

impl Validate for VoltageMap {
    fn validate(&self, p: &str) -> Result<(), ConfigError> {
        let key = join(p, "level_min_voltage");
        let v = &self.level_min_voltage;
        if v.len() != MAX_LEVEL as usize {
            return Err(ConfigError::new(
                key,
                format!("needs {MAX_LEVEL} voltages (the lowest voltage of levels 1..6), found {}", v.len()),
            ));
        }
        for (i, x) in v.iter().enumerate() {
            if !(x.is_finite() && *x > 0.0) {
                return Err(ConfigError::new(format!("{key}[{i}]"), format!("{x} is not a positive voltage")));
            }
            if i > 0 && *x <= v[i - 1] {
                return Err(ConfigError::new(
                    format!("{key}[{i}]"),
                    format!("voltages must rise strictly with the level: {x} follows {}", v[i - 1]),
                ));
            }
        }
        Ok(())
    }
}

impl VoltageMap {
    /// The battery level of a voltage (which the caller has checked is finite).
    pub fn level(&self, voltage: f64) -> u8 {
        self.level_min_voltage.iter().take_while(|b| voltage >= **b).count() as u8
    }

    /// The voltage below which the robot is at `level` or lower: the upper boundary of `level`.
    pub fn upper_boundary(&self, level: u8) -> Option<f64> {
        self.level_min_voltage.get(level as usize).copied()
    }
}

/// `config/energy.yaml`: everything the energy level is configured by.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EnergyConfig {
    pub learning: LearningParams,
    pub environment: EnvironmentParams,
    pub voltage_map: VoltageMap,
}

impl Validate for EnergyConfig {
    fn validate(&self, p: &str) -> Result<(), ConfigError> {
        self.learning.validate(&join(p, "learning"))?;
        self.environment.validate(&join(p, "environment"))?;
        self.voltage_map.validate(&join(p, "voltage_map"))
    }
}

impl EnergyConfig {
    /// The hyper-parameters a table records it was learned with.
    pub fn hyperparameters(&self) -> Vec<(String, f64)> {
        let l = &self.learning;
        let e = &self.environment;
        [
            ("learning_rate", l.learning_rate),
            ("discount", l.discount),
            ("initial_epsilon", l.initial_epsilon),
            ("epsilon_decay", l.epsilon_decay),
            ("max_steps", l.max_steps as f64),
            ("episodes", l.episodes as f64),
            ("play_reward", e.play_reward),
            ("dock_reward", e.dock_reward),
            ("depletion_penalty_per_step", e.depletion_penalty_per_step),
            ("drain_probability", e.drain_probability),
            ("charge_levels_per_step", e.charge_levels_per_step as f64),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_string(), v))
        .collect()
    }
}

/// The whole of `config/energy.yaml`: the section under its top-level key `energy`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnergyFile {
    pub energy: EnergyConfig,
}

impl Validate for EnergyFile {
    fn validate(&self, p: &str) -> Result<(), ConfigError> {
        self.energy.validate(&join(p, "energy"))
    }
}

/// One transition of the simulated environment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transition {
    pub next_state: usize,
    pub reward: f64,
    pub terminal: bool,
}

/// The paper's simulated environment. Play: reward +100, the robot is (or becomes) playing,
/// and with `drain_probability` the battery drops a level; reaching level 0 while playing ends
/// the episode with the depletion penalty instead. Go to dock: reward -100, the robot is at the
/// dock and the battery gains `charge_levels_per_step` levels. The step counter for the penalty
/// counts play steps since the robot last left the dock and resets at the dock.
#[derive(Debug, Clone)]
pub struct EnergyEnv {
    params: EnvironmentParams,
    pub mode: Mode,
    pub level: u8,
    pub steps_since_dock: u32,
}

impl EnergyEnv {
    /// The initial state: playing at level 6.
    pub fn new(params: EnvironmentParams) -> Self {
        EnergyEnv { params, mode: Mode::Playing, level: MAX_LEVEL, steps_since_dock: 0 }
    }

    pub fn reset(&mut self) {
        self.mode = Mode::Playing;
        self.level = MAX_LEVEL;
        self.steps_since_dock = 0;
    }

    pub fn state(&self) -> usize {
        state_index(self.mode, self.level)
    }

    pub fn step<R: Rng + ?Sized>(&mut self, action: EnergyAction, rng: &mut R) -> Transition {
        match action {
            EnergyAction::Play => {
                self.mode = Mode::Playing;
                self.steps_since_dock += 1;
                if rng.gen::<f64>() < self.params.drain_probability {
                    self.level = self.level.saturating_sub(1);
                }
                if self.level == 0 {
                    let penalty = self.params.depletion_penalty_per_step * self.steps_since_dock as f64;
                    Transition { next_state: self.state(), reward: -penalty, terminal: true }
                } else {
                    Transition { next_state: self.state(), reward: self.params.play_reward, terminal: false }
                }
            }
            EnergyAction::GoToDock => {
                self.mode = Mode::Charging;
                self.steps_since_dock = 0;
                self.level = (self.level + self.params.charge_levels_per_step).min(MAX_LEVEL);
                Transition { next_state: self.state(), reward: self.params.dock_reward, terminal: false }
            }
        }
    }
}

/// Per-episode figures of a training run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EpisodeStats {
    pub steps: u32,
    pub total_reward: f64,
    pub depleted: bool,
    pub epsilon: f64,
}

/// The result of a training run.
#[derive(Debug, Clone)]
pub struct Trained {
    pub table: QTable,
    pub episodes: Vec<EpisodeStats>,
    pub final_epsilon: f64,
}

/// Trains a fresh table with epsilon-greedy Q-learning, as the paper's simulation does.
pub fn train<R: Rng + ?Sized>(cfg: &EnergyConfig, rng: &mut R) -> Trained {
    let mut table = QTable::new(2 * LEVELS, 2);
    let mut stats = Vec::with_capacity(cfg.learning.episodes as usize);
    let final_epsilon = train_into(&mut table, cfg, rng, |s| stats.push(s));
    Trained { table, episodes: stats, final_epsilon }
}

/// Trains `table` in place, calling `on_episode` after every episode; returns the final epsilon.
///
/// The table is the energy table, `2 * LEVELS` states x 2 actions. Training runs a loop
/// specialised to that shape (the table copied into a fixed-size array, no `QTable` calls and
/// their shape checks or slice loops, the environment inlined, uniform draws compared as
/// integers); it draws the same random numbers in the same order and does the same
/// floating-point operations as stepping [`EnergyEnv`] and choosing with [`EpsilonGreedy`], so
/// it gives the same table, episode figures and generator state bit for bit (a test checks it
/// against that generic loop). A table of any other shape goes through the generic loop.
pub fn train_into<R: Rng + ?Sized>(
    table: &mut QTable,
    cfg: &EnergyConfig,
    rng: &mut R,
    on_episode: impl FnMut(EpisodeStats),
) -> f64 {
    if (table.n_states(), table.n_actions()) == (2 * LEVELS, 2) {
        if let Ok(values) = table.values_mut().try_into() {
            return train_kernel(values, cfg, rng, on_episode);
        }
    }
    train_generic(table, cfg, rng, on_episode)
}

/// The training loop written with the environment and policy types: the reference the kernel
/// must match, and the path for tables of another shape.
fn train_generic<R: Rng + ?Sized>(
    table: &mut QTable,
    cfg: &EnergyConfig,
    rng: &mut R,
    mut on_episode: impl FnMut(EpisodeStats),
) -> f64 {
    let l = &cfg.learning;
    let mut policy = EpsilonGreedy { epsilon: l.initial_epsilon, decay: l.epsilon_decay };
    let mut env = EnergyEnv::new(cfg.environment.clone());
    for _ in 0..l.episodes {
        env.reset();
        let mut total = 0.0;
        let mut steps = 0;
        let mut depleted = false;
        while steps < l.max_steps {
            let s = env.state();
            let a = policy.choose(table.row(s), rng);
            let t = env.step(EnergyAction::from_index(a), rng);
            table.update(s, a, t.reward, (!t.terminal).then_some(t.next_state), l.learning_rate, l.discount);
            total += t.reward;
            steps += 1;
            if t.terminal {
                depleted = true;
                break;
            }
        }
        on_episode(EpisodeStats { steps, total_reward: total, depleted, epsilon: policy.epsilon });
        policy.end_episode();
    }
    policy.epsilon
}

/// `rng.gen::<f64>() < p` is `(rng.next_u64() >> 11) < below(p)`: rand's uniform f64 is
/// `(next_u64() >> 11) * 2^-53`, and for an integer k, `k * 2^-53 < p` exactly when
/// `k < ceil(p * 2^53)` (scaling by a power of two is exact; a NaN or negative p gives 0,
/// never true; p >= 1 gives at least 2^53, always true). This leans on rand 0.8's float
/// sampling; `kernel_matches_the_generic_loop_bit_for_bit` would catch a rand that changed it.
fn below(p: f64) -> u64 {
    (p * (1u64 << 53) as f64).ceil() as u64
}

/// max_a Q(s, a) over a row of two, exactly as [`QTable::max`] folds it (NaNs included).
#[inline(always)]
fn max2(row: &[f64; 2]) -> f64 {
    f64::NEG_INFINITY.max(row[0]).max(row[1])
}

/// [`train_generic`] for the energy table's own shape; see [`train_into`].
fn train_kernel<R: Rng + ?Sized>(
    values: &mut [f64; 2 * 2 * LEVELS],
    cfg: &EnergyConfig,
    rng: &mut R,
    mut on_episode: impl FnMut(EpisodeStats),
) -> f64 {
    const PLAY: usize = EnergyAction::Play as usize;
    const CHARGING: usize = Mode::Charging as usize * LEVELS;
    let l = &cfg.learning;
    let e = &cfg.environment;
    let (alpha, gamma) = (l.learning_rate, l.discount);
    let drain_below = below(e.drain_probability);
    let mut q = [[0.0f64; 2]; 2 * LEVELS];
    for (row, v) in q.iter_mut().zip(values.chunks_exact(2)) {
        *row = [v[0], v[1]];
    }
    let mut policy = EpsilonGreedy { epsilon: l.initial_epsilon, decay: l.epsilon_decay };
    for _ in 0..l.episodes {
        let explore_below = below(policy.epsilon);
        // The state as its table index: Mode::Playing * LEVELS + level, then Charging's.
        let mut level = MAX_LEVEL;
        let mut s = level as usize;
        let mut steps_since_dock = 0u32;
        let mut total = 0.0;
        let mut steps = 0;
        let mut depleted = false;
        while steps < l.max_steps {
            // EpsilonGreedy::choose: ties go to play.
            let a = if rng.next_u64() >> 11 < explore_below {
                rng.gen_range(0..2usize)
            } else {
                usize::from(q[s][1] > q[s][0])
            };
            // EnergyEnv::step.
            let (reward, next) = if a == PLAY {
                steps_since_dock += 1;
                let drained = rng.next_u64() >> 11 < drain_below;
                level = level.saturating_sub(u8::from(drained));
                if level == 0 {
                    (-(e.depletion_penalty_per_step * steps_since_dock as f64), None)
                } else {
                    (e.play_reward, Some(level as usize))
                }
            } else {
                steps_since_dock = 0;
                level = (level + e.charge_levels_per_step).min(MAX_LEVEL);
                (e.dock_reward, Some(CHARGING + level as usize))
            };
            // QTable::update (Eq. 1).
            let target = match next {
                Some(n) => reward + gamma * max2(&q[n]),
                None => reward,
            };
            let td = target - q[s][a];
            q[s][a] += alpha * td;
            total += reward;
            steps += 1;
            match next {
                Some(n) => s = n,
                None => {
                    depleted = true;
                    break;
                }
            }
        }
        on_episode(EpisodeStats { steps, total_reward: total, depleted, epsilon: policy.epsilon });
        policy.end_episode();
    }
    for (v, row) in values.chunks_exact_mut(2).zip(&q) {
        v.copy_from_slice(row);
    }
    policy.epsilon
}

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

/// A decision read off a learned table, with the reason for it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Decision {
    pub action: EnergyAction,
    pub mode: Mode,
    pub level: u8,
    pub voltage: f64,
    pub q_play: f64,
    pub q_dock: f64,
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
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

    #[test]
    fn voltage_map_levels_and_boundaries() {
        let m = VoltageMap::default();
        assert_eq!(m.level(3.0), 0);
        assert_eq!(m.level(4.2), 1);
        assert_eq!(m.level(4.39), 1);
        assert_eq!(m.level(4.4), 2);
        assert_eq!(m.level(5.6), 6);
        assert_eq!(m.upper_boundary(1), Some(4.4));
        assert_eq!(m.upper_boundary(6), None);
    }

    #[test]
    fn environment_follows_the_paper() {
        let p = EnvironmentParams { drain_probability: 1.0, ..Default::default() };
        let mut env = EnergyEnv::new(p);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(0);
        assert_eq!(env.state(), state_index(Mode::Playing, 6));
        let t = env.step(EnergyAction::Play, &mut rng);
        assert_eq!((t.reward, t.terminal, env.level), (100.0, false, 5));
        let t = env.step(EnergyAction::GoToDock, &mut rng);
        assert_eq!((t.reward, env.mode, env.level), (-100.0, Mode::Charging, 6));
        for _ in 0..5 {
            env.step(EnergyAction::Play, &mut rng);
        }
        let t = env.step(EnergyAction::Play, &mut rng);
        // Six play steps since leaving the dock: penalty 600.
        assert_eq!((t.reward, t.terminal, env.level), (-600.0, true, 0));
    }

    #[test]
    fn same_seed_same_table_bit_for_bit() {
        let cfg = EnergyConfig::default();
        let a = train(&cfg, &mut Xoshiro256PlusPlus::seed_from_u64(42)).table;
        let b = train(&cfg, &mut Xoshiro256PlusPlus::seed_from_u64(42)).table;
        let c = train(&cfg, &mut Xoshiro256PlusPlus::seed_from_u64(43)).table;
        let bits = |q: &QTable| q.rows().flatten().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&a), bits(&b));
        assert_ne!(bits(&a), bits(&c));
    }

    type Trainer = fn(&mut QTable, &EnergyConfig, &mut Xoshiro256PlusPlus, &mut dyn FnMut(EpisodeStats)) -> f64;

    /// Everything a training produces as bits: the table, the episodes (steps, total reward,
    /// depleted, epsilon), the final epsilon, and the generator's next draw.
    type RunBits = (Vec<u64>, Vec<(u32, u64, bool, u64)>, u64, u64);

    fn run_bits(cfg: &EnergyConfig, seed: u64, trainer: Trainer) -> RunBits {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let mut table = QTable::new(2 * LEVELS, 2);
        let mut episodes = Vec::new();
        let eps = trainer(&mut table, cfg, &mut rng, &mut |e| {
            episodes.push((e.steps, e.total_reward.to_bits(), e.depleted, e.epsilon.to_bits()))
        });
        let bits = table.rows().flatten().map(|v| v.to_bits()).collect();
        (bits, episodes, eps.to_bits(), rng.gen())
    }

    #[test]
    fn kernel_matches_the_generic_loop_bit_for_bit() {
        let base = EnergyConfig::default();
        let mut cfgs = vec![base.clone()];
        let mut push = |f: &dyn Fn(&mut EnergyConfig)| {
            let mut c = base.clone();
            f(&mut c);
            cfgs.push(c);
        };
        push(&|c| c.environment.drain_probability = 1.0);
        push(&|c| c.environment.drain_probability = 0.0);
        push(&|c| c.environment.drain_probability = 0.5);
        push(&|c| c.environment.charge_levels_per_step = 1);
        push(&|c| c.environment.charge_levels_per_step = MAX_LEVEL);
        push(&|c| c.environment.depletion_penalty_per_step = 0.0);
        push(&|c| c.environment.play_reward = 0.0);
        push(&|c| c.environment.dock_reward = 3.5);
        push(&|c| c.learning.initial_epsilon = 1.0);
        push(&|c| c.learning.initial_epsilon = 0.0);
        push(&|c| c.learning.epsilon_decay = 1.0);
        push(&|c| c.learning.learning_rate = 1.0);
        push(&|c| c.learning.discount = 0.0);
        push(&|c| c.learning.max_steps = 1);
        push(&|c| c.learning.episodes = 3);
        for cfg in &cfgs {
            for seed in 0..8 {
                let fast = run_bits(cfg, seed, |t, c, r, f| train_into(t, c, r, f));
                let generic = run_bits(cfg, seed, |t, c, r, f| train_generic(t, c, r, f));
                assert!(fast == generic, "seed {seed}, {cfg:?}");
            }
        }
    }

    #[test]
    fn integer_bernoulli_is_the_float_comparison() {
        let scale = 1.0 / (1u64 << 53) as f64;
        let tiny = f64::from_bits(1);
        let mut ps = vec![0.0, -0.0, 1.0, 0.2, 0.3, 0.99, 0.5, tiny, 1e-300, -0.5, 2.0, f64::INFINITY, f64::NAN];
        for k in [1u64, 2, 12345, (1 << 52) + 7, (1 << 53) - 1] {
            let p = k as f64 * scale;
            ps.extend([p, f64::from_bits(p.to_bits() - 1), f64::from_bits(p.to_bits() + 1)]);
        }
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
        let mut ks: Vec<u64> = (0..10_000).map(|_| rng.gen::<u64>() >> 11).collect();
        ks.extend([0, 1, 2, 12344, 12345, 12346, (1 << 52) + 6, (1 << 52) + 7, (1 << 52) + 8, (1 << 53) - 1]);
        for p in ps {
            for &k in &ks {
                assert_eq!(k as f64 * scale < p, k < below(p), "k {k}, p {p:e}");
            }
        }
    }

    #[test]
    fn decision_reads_the_table() {
        let mut t = QTable::new(2 * LEVELS, 2);
        t.set(state_index(Mode::Playing, 1), 1, 5.0);
        let m = VoltageMap::default();
        let d = decide(&t, &m, 4.3, Mode::Playing);
        assert_eq!((d.action, d.level, d.q_dock), (EnergyAction::GoToDock, 1, 5.0));
        assert_eq!(decide(&t, &m, 4.5, Mode::Playing).action, EnergyAction::Play);
        let th = threshold(&t, &m).unwrap();
        assert_eq!((th.level, th.voltage, th.clean), (1, Some(4.4), false));
    }

    #[test]
    fn validation_names_keys() {
        let mut c = EnergyConfig::default();
        c.learning.learning_rate = -0.5;
        assert_eq!(c.validate("energy").unwrap_err().key, "energy.learning.learning_rate");
        let mut c = EnergyConfig::default();
        c.voltage_map.level_min_voltage[3] = 4.5;
        assert_eq!(c.validate("energy").unwrap_err().key, "energy.voltage_map.level_min_voltage[3]");
        let mut c = EnergyConfig::default();
        c.learning.discount = 1.5;
        assert_eq!(c.validate("energy").unwrap_err().key, "energy.learning.discount");
    }
}

/// The energy level on the robot: reads decisions off a table and, when learning online, keeps
/// Q-learning from what happens. A step is a change of the observed state (mode or level).
#[derive(Debug, Clone)]
pub struct OnlineEnergy {
    pub table: QTable,
    cfg: EnergyConfig,
    /// Exploration rate while learning online (0: greedy).
    pub epsilon: f64,
    pub learning: bool,
    pub updates: u64,
    pub episodes: u64,
    last: Option<(usize, EnergyAction)>,
    last_decision: Option<(usize, EnergyAction)>,
    steps_since_dock: u32,
}

impl OnlineEnergy {
    pub fn new(table: QTable, cfg: EnergyConfig, epsilon: f64, learning: bool, episodes: u64) -> Self {
        OnlineEnergy {
            table,
            cfg,
            epsilon,
            learning,
            updates: 0,
            episodes,
            last: None,
            last_decision: None,
            steps_since_dock: 0,
        }
    }

    pub fn config(&self) -> &EnergyConfig {
        &self.cfg
    }

    /// The robot is now in (mode, level): learn from the step that led here (when learning),
    /// then decide. Call only when the observed state changed (or for the first reading).
    pub fn observe<R: Rng + ?Sized>(&mut self, mode: Mode, level: u8, voltage: f64, rng: &mut R) -> Decision {
        let s = state_index(mode, level);
        let e = &self.cfg.environment;
        let depleted = mode == Mode::Playing && level == 0;
        if mode == Mode::Charging {
            self.steps_since_dock = 0;
        }
        if let Some((prev, action)) = self.last.take() {
            if self.learning {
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
            if let Some((_, previous)) = self.last_decision {
                d.action = previous;
            }
        }
        if self.learning {
            let policy = EpsilonGreedy { epsilon: self.epsilon, decay: 1.0 };
            d.action = EnergyAction::from_index(policy.choose(self.table.row(s), rng));
        }
        if !depleted {
            self.last = Some((s, d.action));
        }
        self.last_decision = Some((s, d.action));
        d
    }

    /// Forget the step under way (after a reset or a reload).
    pub fn forget_step(&mut self) {
        self.last = None;
    }
}

/// Follows a noisy voltage: a low-pass filter, then the level with hysteresis, so the level
/// (and the decision) does not flicker at a boundary.
#[derive(Debug, Clone)]
pub struct LevelTracker {
    /// Weight of a new reading in the filter, (0, 1].
    pub smoothing: f64,
    /// Volts the filtered voltage must pass a boundary by before the level changes.
    pub hysteresis: f64,
    filtered: Option<f64>,
    level: Option<u8>,
}

impl LevelTracker {
    pub fn new(smoothing: f64, hysteresis: f64) -> Self {
        LevelTracker { smoothing, hysteresis, filtered: None, level: None }
    }

    pub fn voltage(&self) -> Option<f64> {
        self.filtered
    }

    pub fn level(&self) -> Option<u8> {
        self.level
    }

    /// Feeds a (sane, finite) reading; returns the level, and whether it changed.
    pub fn update(&mut self, voltage: f64, map: &VoltageMap) -> (u8, bool) {
        let f = match self.filtered {
            Some(f) => f + self.smoothing * (voltage - f),
            None => voltage,
        };
        self.filtered = Some(f);
        let raw = map.level(f);
        let new = match self.level {
            None => raw,
            Some(cur) if raw > cur => {
                // Rising: the filtered voltage must clear the boundary above `cur` by the margin.
                if map.level(f - self.hysteresis) > cur {
                    map.level(f - self.hysteresis)
                } else {
                    cur
                }
            }
            Some(cur) if raw < cur => {
                if map.level(f + self.hysteresis) < cur {
                    map.level(f + self.hysteresis)
                } else {
                    cur
                }
            }
            Some(cur) => cur,
        };
        let changed = self.level != Some(new);
        self.level = Some(new);
        (new, changed)
    }
}

#[cfg(test)]
mod online_tests {
    use super::*;
    use rand::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

    #[test]
    fn level_tracker_has_hysteresis() {
        let m = VoltageMap::default();
        let mut t = LevelTracker::new(1.0, 0.02);
        assert_eq!(t.update(4.45, &m), (2, true));
        assert_eq!(t.update(4.39, &m), (2, false)); // within the margin of the 4.4 V boundary
        assert_eq!(t.update(4.41, &m), (2, false));
        assert_eq!(t.update(4.37, &m), (1, true));
        assert_eq!(t.update(4.41, &m), (1, false));
        assert_eq!(t.update(4.43, &m), (2, true));
    }

    #[test]
    fn online_learning_updates_from_observed_steps() {
        let cfg = EnergyConfig::default();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(0);
        let mut o = OnlineEnergy::new(QTable::new(2 * LEVELS, 2), cfg, 0.0, true, 0);
        let d = o.observe(Mode::Playing, 2, 4.5, &mut rng);
        assert_eq!(d.action, EnergyAction::Play);
        o.observe(Mode::Playing, 1, 4.3, &mut rng);
        // Q(playing/2, play) += 0.1 * (100 + 0.9 * 0 - 0)
        assert_eq!(o.table.get(state_index(Mode::Playing, 2), 0), 10.0);
        o.observe(Mode::Playing, 0, 4.1, &mut rng);
        // Depleted after 2 playing steps: penalty -200, terminal.
        assert_eq!(o.table.get(state_index(Mode::Playing, 1), 0), -20.0);
        assert_eq!((o.updates, o.episodes), (2, 1));
        // An unlearned state keeps the decision in force: arriving at the dock at level 1.
        let trained = train(&EnergyConfig::default(), &mut rng).table;
        let mut o = OnlineEnergy::new(trained, EnergyConfig::default(), 0.0, false, 0);
        assert_eq!(o.observe(Mode::Playing, 1, 4.3, &mut rng).action, EnergyAction::GoToDock);
        assert_eq!(o.observe(Mode::Charging, 1, 4.3, &mut rng).action, EnergyAction::GoToDock);
        assert_eq!(o.observe(Mode::Charging, 2, 4.5, &mut rng).action, EnergyAction::GoToDock);
        assert_eq!(o.observe(Mode::Charging, 6, 5.3, &mut rng).action, EnergyAction::Play);
        let mut frozen = OnlineEnergy::new(QTable::new(2 * LEVELS, 2), EnergyConfig::default(), 0.5, false, 0);
        frozen.observe(Mode::Playing, 2, 4.5, &mut rng);
        frozen.observe(Mode::Playing, 1, 4.3, &mut rng);
        assert_eq!(frozen.updates, 0);
    }
}
