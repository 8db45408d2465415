//! Training the energy table in the simulated environment, as the paper's simulation does.

use rand::Rng;

use super::{EnergyAction, EnergyConfig, EnergyEnv, Mode, LEVELS, MAX_LEVEL};
use crate::policy::EpsilonGreedy;
use crate::qtable::QTable;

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

/// Trains a fresh table with epsilon-greedy Q-learning, as the paper's simulation does, then
/// the charging rows that simulation leaves untrained ([`train_charging_rows`]).
pub fn train<R: Rng + ?Sized>(cfg: &EnergyConfig, rng: &mut R) -> Trained {
    let mut table = QTable::new(2 * LEVELS, 2);
    let mut stats = Vec::with_capacity(cfg.learning.episodes as usize);
    let final_epsilon = train_into(&mut table, cfg, rng, |s| stats.push(s));
    train_charging_rows(&mut table, cfg, rng);
    Trained { table, episodes: stats, final_epsilon }
}

/// Simulated steps taken from each untrained charging value by [`train_charging_rows`].
pub const CHARGING_ROW_STEPS: u32 = 100;

/// Trains every value of the charging rows that the paper's episodes never updated (still
/// exactly 0). The episodes start playing at level 6, and a step at the dock gains
/// `charge_levels_per_step` levels, so with 2 the robot is never docked at levels 0-2 in
/// simulation; on the robot it is (after the safety rule, a restart, a person's help). Each such
/// value gets [`CHARGING_ROW_STEPS`] Q-updates from simulated steps taken from that state, from
/// full down (a step at the dock leads up, to a row done already), bootstrapping on the trained
/// table. The playing rows, the paper's result, are not touched.
pub fn train_charging_rows<R: Rng + ?Sized>(table: &mut QTable, cfg: &EnergyConfig, rng: &mut R) {
    let l = &cfg.learning;
    for level in (0..=MAX_LEVEL).rev() {
        let s = super::state_index(Mode::Charging, level);
        let untrained: Vec<usize> = (0..2).filter(|&a| table.get(s, a) == 0.0).collect();
        for _ in 0..CHARGING_ROW_STEPS {
            for &a in &untrained {
                let mut env = EnergyEnv::new(cfg.environment.clone());
                env.mode = Mode::Charging;
                env.level = level;
                let t = env.step(EnergyAction::from_index(a), rng);
                table.update(s, a, t.reward, (!t.terminal).then_some(t.next_state), l.learning_rate, l.discount);
            }
        }
    }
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

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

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
    fn every_reachable_row_is_trained() {
        // Issue 14: with charge_levels_per_step 2 the rows charging/0-2 were never trained, and a
        // tie there kept whatever was in force. playing/0 is the safety rule's (and terminal).
        for k in 1..=MAX_LEVEL {
            let mut cfg = EnergyConfig::default();
            cfg.environment.charge_levels_per_step = k;
            for seed in 0..20 {
                let t = train(&cfg, &mut Xoshiro256PlusPlus::seed_from_u64(seed)).table;
                for s in 1..2 * LEVELS {
                    let row = t.row(s);
                    assert!(row[0] != 0.0 && row[1] != 0.0, "k {k}, seed {seed}: row {s} untrained: {row:?}");
                }
                // Docked at level 0 (where play is a depletion) the trained table stays to charge.
                let s = crate::energy::state_index(Mode::Charging, 0);
                assert_eq!(t.greedy(s), EnergyAction::GoToDock as usize, "k {k}, seed {seed}: {:?}", t.row(s));
            }
        }
    }

    #[test]
    fn the_charging_pass_leaves_the_playing_rows_alone() {
        let cfg = EnergyConfig::default();
        let mut table = QTable::new(2 * LEVELS, 2);
        train_into(&mut table, &cfg, &mut Xoshiro256PlusPlus::seed_from_u64(5), |_| {});
        let t = train(&cfg, &mut Xoshiro256PlusPlus::seed_from_u64(5)).table;
        for s in 0..LEVELS {
            assert_eq!(table.row(s), t.row(s));
        }
        let visited = (LEVELS..2 * LEVELS).filter(|&s| table.row(s).iter().all(|v| *v != 0.0));
        for s in visited {
            assert_eq!(table.row(s), t.row(s), "a trained charging row changed");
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
}
