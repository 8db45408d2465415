//! Synthetic users for the engagement level: a persona says which action the person likes after
//! which motion state, how often they pat the body, and when they end an episode. The CLI's
//! simulation and the mock robot both play a persona.

use std::collections::BTreeMap;

use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::config::{check_range, join, ConfigError, Validate};
use crate::engagement::{
    validate_person_id, EngageAction, EngagementConfig, EngagementLearner, Event, Input, MotionState, N_ACTIONS,
    N_STATES,
};

/// A persona file (`config/persona_*.yaml`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Persona {
    /// The person id the robot recognises this user as.
    pub name: String,
    #[serde(default)]
    pub description: String,
    /// Motion state -> the action this person rewards with a head pat when the robot does it
    /// in that state. States left out have no favourite.
    pub likes: BTreeMap<MotionState, EngageAction>,
    /// Chance of a head pat when the robot does the liked action.
    #[serde(default = "defaults::head_pat")]
    pub head_pat_probability: f64,
    /// Chance of a head pat for any other action.
    #[serde(default = "defaults::stray_pat")]
    pub stray_pat_probability: f64,
    /// Chance, per action, of a body pat (asking the robot to adapt faster).
    #[serde(default = "defaults::body_pat")]
    pub body_pat_probability: f64,
    /// The person gives the end signal after a number of actions drawn uniformly from [min, max].
    #[serde(default = "defaults::episode_steps")]
    pub episode_steps: [u32; 2],
    /// A head pat comes this many seconds after the action starts, uniform in [min, max].
    #[serde(default = "defaults::pat_delay")]
    pub pat_delay: [f64; 2],
    /// Photos of this person's face (file names, relative to the mock's `~face_dir`), which the
    /// mock robot's cameras show while the person is in front of it. None: no face is shown.
    #[serde(default)]
    pub faces: Vec<String>,
}

mod defaults {
    pub fn head_pat() -> f64 {
        0.9
    }
    pub fn stray_pat() -> f64 {
        0.05
    }
    pub fn body_pat() -> f64 {
        0.3
    }
    pub fn episode_steps() -> [u32; 2] {
        [15, 25]
    }
    pub fn pat_delay() -> [f64; 2] {
        [1.0, 3.0]
    }
}

impl Validate for Persona {
    fn validate(&self, p: &str) -> Result<(), ConfigError> {
        validate_person_id(&self.name).map_err(|e| ConfigError::new(join(p, "name"), e.to_string()))?;
        if self.likes.is_empty() {
            return Err(ConfigError::new(join(p, "likes"), "names no liked action"));
        }
        check_range(p, "head_pat_probability", self.head_pat_probability, 0.0, 1.0, false)?;
        check_range(p, "stray_pat_probability", self.stray_pat_probability, 0.0, 1.0, false)?;
        check_range(p, "body_pat_probability", self.body_pat_probability, 0.0, 1.0, false)?;
        let [lo, hi] = self.episode_steps;
        if lo == 0 || lo > hi {
            return Err(ConfigError::new(join(p, "episode_steps"), format!("[{lo}, {hi}] is not 1 <= min <= max")));
        }
        let [a, b] = self.pat_delay;
        if !(a.is_finite() && b.is_finite() && 0.0 <= a && a <= b) {
            return Err(ConfigError::new(join(p, "pat_delay"), format!("[{a}, {b}] is not 0 <= min <= max")));
        }
        Ok(())
    }
}

/// How the user answers one action.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reaction {
    /// Seconds after the action starts at which the user pats the head, if they do.
    pub head_pat_after: Option<f64>,
    pub body_pat: bool,
    /// The user gives the end signal once this action's feedback is in.
    pub end_after: bool,
}

/// A persona being played: it remembers how far into the episode it is.
#[derive(Debug, Clone)]
pub struct SyntheticUser {
    pub persona: Persona,
    steps_left: u32,
}

impl SyntheticUser {
    pub fn new(persona: Persona) -> Self {
        SyntheticUser { persona, steps_left: 0 }
    }

    pub fn begin_episode<R: Rng + ?Sized>(&mut self, rng: &mut R) {
        let [lo, hi] = self.persona.episode_steps;
        self.steps_left = rng.gen_range(lo..=hi);
    }

    /// Whether this person likes `action` done in `state`.
    pub fn likes(&self, state: MotionState, action: EngageAction) -> bool {
        self.persona.likes.get(&state) == Some(&action)
    }

    pub fn react<R: Rng + ?Sized>(&mut self, state: MotionState, action: EngageAction, rng: &mut R) -> Reaction {
        let p = &self.persona;
        let pat_chance = if self.likes(state, action) { p.head_pat_probability } else { p.stray_pat_probability };
        let head_pat_after = (rng.gen::<f64>() < pat_chance).then(|| {
            let [a, b] = p.pat_delay;
            a + (b - a) * rng.gen::<f64>()
        });
        let body_pat = rng.gen::<f64>() < p.body_pat_probability;
        self.steps_left = self.steps_left.saturating_sub(1);
        Reaction { head_pat_after, body_pat, end_after: self.steps_left == 0 }
    }
}

/// The learner's view of one person after an episode.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EpisodeRecord {
    pub episode: u32,
    pub steps: u32,
    pub rewarded: u32,
    pub temperature: f64,
    /// Per motion state, per action.
    pub probabilities: [[f64; N_ACTIONS]; N_STATES],
    pub q: [[f64; N_ACTIONS]; N_STATES],
    /// Actions chosen in each motion state during this episode.
    pub visits: [u32; N_STATES],
}

/// Runs `episodes` episodes of the engagement learner against a persona, in simulated time.
/// Each action is answered by the persona: a body pat half a second in, a head pat at its
/// delay (which ends the step at once), or no pat (the step times out); the end signal follows
/// the last action's feedback.
pub fn simulate<R: Rng + ?Sized>(
    cfg: &EngagementConfig,
    persona: &Persona,
    episodes: u32,
    rng: &mut R,
) -> (EngagementLearner, Vec<EpisodeRecord>) {
    let mut cfg = cfg.clone();
    // The simulated user stays in view until their end signal: never timed out as gone.
    cfg.person_timeout = f64::INFINITY;
    if !cfg.persons.contains(&persona.name) {
        cfg.persons.push(persona.name.clone());
    }
    let mut learner = EngagementLearner::new(cfg);
    let mut user = SyntheticUser::new(persona.clone());
    let mut records = Vec::with_capacity(episodes as usize);
    let mut out = Vec::new();
    let mut now = crate::time::RosTime::from_secs(0.0);
    for episode in 1..=episodes {
        user.begin_episode(rng);
        let mut visits = [0u32; N_STATES];
        let mut rewarded = 0;
        out.clear();
        learner.handle(Input::PersonSeen(persona.name.clone()), now, rng, &mut out);
        while let Some((state, action)) = last_choice(&out) {
            visits[state as usize] += 1;
            let started = now;
            let r = user.react(state, action, rng);
            out.clear();
            if r.body_pat {
                learner.handle(Input::BodyPat, started + 0.5_f64.min(learner.config().action_duration), rng, &mut out);
            }
            match r.head_pat_after {
                Some(d) => {
                    now = started + d;
                    rewarded += 1;
                    learner.handle(Input::HeadPat, now, rng, &mut out);
                }
                None => {
                    now = learner.step_deadline().expect("an action is under way") + 1e-3;
                    learner.handle(Input::Tick, now, rng, &mut out);
                }
            }
            if r.end_after {
                learner.handle(Input::EndSignal, now, rng, &mut out);
                break;
            }
        }
        let m = learner.model(&persona.name).expect("the persona is registered");
        let mut probabilities = [[0.0; N_ACTIONS]; N_STATES];
        let mut q = [[0.0; N_ACTIONS]; N_STATES];
        for s in MotionState::ALL {
            probabilities[s as usize] = m.probabilities(s);
            q[s as usize].copy_from_slice(m.table.row(s as usize));
        }
        records.push(EpisodeRecord {
            episode,
            steps: visits.iter().sum(),
            rewarded,
            temperature: m.temperature,
            probabilities,
            q,
            visits,
        });
        now += 10.0;
    }
    (learner, records)
}

fn last_choice(out: &[Event]) -> Option<(MotionState, EngageAction)> {
    out.iter().rev().find_map(|e| match e {
        Event::ActionChosen { state, action, .. } => Some((*state, *action)),
        _ => None,
    })
}
