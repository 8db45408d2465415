//! The paper's simulated environment for the energy level.

use rand::Rng;

use super::{state_index, EnergyAction, EnvironmentParams, Mode, MAX_LEVEL};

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

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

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
}
