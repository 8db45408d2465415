//! The engagement level (paper Sec. 4.2): softmax Q-learning keyed by the recognised person and
//! the robot's motion state, actions track a ball / respond to sound / detect a face.
//!
//! [`EngagementLearner`] is a state machine. The caller feeds it [`Input`]s with the time they
//! happened (seconds on any monotonic clock) and an RNG; it answers with [`Event`]s. It never
//! reads a clock itself, so the ROS node, the CLI simulation and the tests drive the same code.

use std::collections::BTreeMap;
use std::fmt;

use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::config::{check_range, join, ConfigError, Validate};
use crate::policy::Softmax;
use crate::qtable::QTable;
use crate::table_file::{TableFile, TableKind};

#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MotionState {
    Inactive = 0,
    TrackingBall = 1,
    RespondingToSound = 2,
    DetectingFace = 3,
}

impl MotionState {
    pub const ALL: [MotionState; 4] =
        [MotionState::Inactive, MotionState::TrackingBall, MotionState::RespondingToSound, MotionState::DetectingFace];

    pub fn from_index(i: usize) -> Option<Self> {
        Self::ALL.get(i).copied()
    }

    pub fn label(self) -> &'static str {
        match self {
            MotionState::Inactive => "inactive",
            MotionState::TrackingBall => "tracking_ball",
            MotionState::RespondingToSound => "responding_to_sound",
            MotionState::DetectingFace => "detecting_face",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EngageAction {
    TrackBall = 0,
    RespondToSound = 1,
    DetectFace = 2,
}

impl EngageAction {
    pub const ALL: [EngageAction; 3] =
        [EngageAction::TrackBall, EngageAction::RespondToSound, EngageAction::DetectFace];

    pub fn from_index(i: usize) -> Option<Self> {
        Self::ALL.get(i).copied()
    }

    pub fn label(self) -> &'static str {
        match self {
            EngageAction::TrackBall => "track_ball",
            EngageAction::RespondToSound => "respond_to_sound",
            EngageAction::DetectFace => "detect_face",
        }
    }

    /// The motion state the robot is in while (and after) carrying out this action.
    pub fn motion(self) -> MotionState {
        match self {
            EngageAction::TrackBall => MotionState::TrackingBall,
            EngageAction::RespondToSound => MotionState::RespondingToSound,
            EngageAction::DetectFace => MotionState::DetectingFace,
        }
    }
}

pub const N_STATES: usize = 4;
pub const N_ACTIONS: usize = 3;

pub fn state_labels() -> Vec<String> {
    MotionState::ALL.iter().map(|s| s.label().to_string()).collect()
}

pub fn action_labels() -> Vec<String> {
    EngageAction::ALL.iter().map(|a| a.label().to_string()).collect()
}

/// What happens when the recognised face is not a registered person. (De)serialised as a plain
/// string, which every param source (YAML, the ROS parameter server) can carry.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub enum UnknownPerson {
    /// Engage with the shared guest table ([`GUEST`]); no registered person's table is touched.
    Guest,
    /// Do not engage at all.
    Ignore,
    /// Register the newcomer: a fresh table of their own.
    Register,
}

impl TryFrom<String> for UnknownPerson {
    type Error = String;
    fn try_from(s: String) -> Result<Self, String> {
        match s.as_str() {
            "guest" => Ok(UnknownPerson::Guest),
            "ignore" => Ok(UnknownPerson::Ignore),
            "register" => Ok(UnknownPerson::Register),
            other => Err(format!("unknown_person {other:?} is not one of guest, ignore, register")),
        }
    }
}

impl From<UnknownPerson> for String {
    fn from(u: UnknownPerson) -> String {
        match u {
            UnknownPerson::Guest => "guest",
            UnknownPerson::Ignore => "ignore",
            UnknownPerson::Register => "register",
        }
        .to_string()
    }
}

/// The id of the shared table used for unregistered people under [`UnknownPerson::Guest`].
pub const GUEST: &str = "_guest";

/// `config/engagement.yaml`. Defaults are the paper's where it gives them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EngagementConfig {
    pub learning_rate: f64,
    pub discount: f64,
    pub initial_temperature: f64,
    /// A body pat multiplies the temperature by this.
    pub temperature_discount: f64,
    /// The temperature never falls below this (ours; the paper has no floor).
    pub min_temperature: f64,
    /// Reward for a head pat during or just after an action (paper: +10).
    pub head_pat_reward: f64,
    /// How long one action runs, seconds (ours).
    pub action_duration: f64,
    /// How long after an action a head pat still rewards it, seconds (ours).
    pub reward_window: f64,
    /// Learn from steps that got no head pat too (reward 0). The paper's routine (its Fig. 2)
    /// updates the Q-value only when the user gives a reward; that is the default.
    pub learn_unrewarded_steps: bool,
    pub unknown_person: UnknownPerson,
    /// Registered persons: each gets a table of their own at start.
    pub persons: Vec<String>,
}

impl Default for EngagementConfig {
    fn default() -> Self {
        EngagementConfig {
            learning_rate: 0.5,
            discount: 0.9,
            initial_temperature: 100.0,
            temperature_discount: 0.9,
            min_temperature: 1.0,
            head_pat_reward: 10.0,
            action_duration: 4.0,
            reward_window: 1.5,
            learn_unrewarded_steps: false,
            unknown_person: UnknownPerson::Guest,
            persons: Vec::new(),
        }
    }
}

impl Validate for EngagementConfig {
    fn validate(&self, p: &str) -> Result<(), ConfigError> {
        check_range(p, "learning_rate", self.learning_rate, 0.0, 1.0, true)?;
        check_range(p, "discount", self.discount, 0.0, 1.0, false)?;
        check_range(p, "initial_temperature", self.initial_temperature, 0.0, 1e9, true)?;
        check_range(p, "temperature_discount", self.temperature_discount, 0.0, 1.0, true)?;
        check_range(p, "min_temperature", self.min_temperature, 0.0, self.initial_temperature, true)?;
        check_range(p, "head_pat_reward", self.head_pat_reward, -1e6, 1e6, false)?;
        check_range(p, "action_duration", self.action_duration, 0.0, 3600.0, true)?;
        check_range(p, "reward_window", self.reward_window, 0.0, 3600.0, false)?;
        for (i, id) in self.persons.iter().enumerate() {
            validate_person_id(id)
                .map_err(|e| ConfigError::new(format!("{}[{i}]", join(p, "persons")), e.to_string()))?;
        }
        Ok(())
    }
}

impl EngagementConfig {
    pub fn hyperparameters(&self) -> Vec<(String, f64)> {
        [
            ("learning_rate", self.learning_rate),
            ("discount", self.discount),
            ("initial_temperature", self.initial_temperature),
            ("temperature_discount", self.temperature_discount),
            ("min_temperature", self.min_temperature),
            ("head_pat_reward", self.head_pat_reward),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_string(), v))
        .collect()
    }
}

/// The whole of `config/engagement.yaml`: the section under its top-level key `engagement`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EngagementFile {
    pub engagement: EngagementConfig,
}

impl Validate for EngagementFile {
    fn validate(&self, p: &str) -> Result<(), ConfigError> {
        self.engagement.validate(&join(p, "engagement"))
    }
}

/// Why a person id was refused.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum PersonIdError {
    Empty,
    TooLong(usize),
    BadCharacter(char),
    Reserved,
}

impl fmt::Display for PersonIdError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PersonIdError::Empty => write!(f, "the person id is empty"),
            PersonIdError::TooLong(n) => {
                write!(f, "the person id has {n} characters, more than 64")
            }
            PersonIdError::BadCharacter(c) => {
                write!(f, "the person id holds {c:?}; only ASCII letters, digits, '-', '_' and '.' are allowed")
            }
            PersonIdError::Reserved => {
                write!(f, "person ids may not start with '_' or '.' (reserved)")
            }
        }
    }
}

impl std::error::Error for PersonIdError {}

/// A person id names a table file, so it is kept to a safe, portable alphabet.
pub fn validate_person_id(id: &str) -> Result<(), PersonIdError> {
    if id.is_empty() {
        return Err(PersonIdError::Empty);
    }
    if id.len() > 64 {
        return Err(PersonIdError::TooLong(id.len()));
    }
    if let Some(c) = id.chars().find(|c| !(c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'))) {
        return Err(PersonIdError::BadCharacter(c));
    }
    if id.starts_with('_') || id.starts_with('.') {
        return Err(PersonIdError::Reserved);
    }
    Ok(())
}

/// What the robot has learned about one person.
#[derive(Debug, Clone, PartialEq)]
pub struct PersonModel {
    pub table: QTable,
    pub temperature: f64,
    pub episodes: u64,
    pub steps: u64,
}

impl PersonModel {
    pub fn new(cfg: &EngagementConfig) -> Self {
        PersonModel {
            table: QTable::new(N_STATES, N_ACTIONS),
            temperature: cfg.initial_temperature,
            episodes: 0,
            steps: 0,
        }
    }

    pub fn probabilities(&self, state: MotionState) -> [f64; N_ACTIONS] {
        let mut p = [0.0; N_ACTIONS];
        crate::policy::softmax_into(self.table.row(state as usize), self.temperature, &mut p);
        p
    }

    /// The file form of this person's table, with the hyper-parameters it was learned with.
    pub fn table_file(&self, person: &str, cfg: &EngagementConfig) -> TableFile {
        let mut f =
            TableFile::new(TableKind::Engagement, state_labels(), action_labels(), cfg.hyperparameters(), &self.table);
        f.person = Some(person.to_string());
        f.episodes = self.episodes;
        f.steps = Some(self.steps);
        f.temperature = Some(self.temperature);
        f
    }

    /// The model a table file holds (its labels already checked by the loader); a file without
    /// a temperature starts from the configured one.
    pub fn from_table_file(file: &TableFile, table: QTable, cfg: &EngagementConfig) -> Self {
        PersonModel {
            table,
            temperature: file.temperature.unwrap_or(cfg.initial_temperature),
            episodes: file.episodes,
            steps: file.steps.unwrap_or(0),
        }
    }
}

/// What the learner is told.
#[derive(Debug, Clone, PartialEq)]
pub enum Input {
    /// A face was recognised as this person id.
    PersonSeen(String),
    /// This person is no longer seen.
    PersonLost(String),
    HeadPat,
    BodyPat,
    /// The user's end-of-episode signal.
    EndSignal,
    /// The energy level sent the robot to charge: no actions, no learning.
    Pause,
    Resume,
    /// Nothing happened; time passed.
    Tick,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum EndReason {
    EndSignal,
    PersonLost,
}

/// What the learner answers.
#[derive(Debug, Clone, PartialEq)]
pub enum Event {
    EpisodeStarted {
        person: String,
    },
    ActionChosen {
        person: String,
        state: MotionState,
        action: EngageAction,
        probabilities: [f64; N_ACTIONS],
        temperature: f64,
    },
    /// A step ended. `updated` says whether its Q-value was learned from (see
    /// [`EngagementConfig::learn_unrewarded_steps`]); `q` is the value after it.
    StepEnded {
        person: String,
        state: MotionState,
        action: EngageAction,
        reward: f64,
        next_state: MotionState,
        updated: bool,
        q: f64,
    },
    TemperatureDiscounted {
        person: String,
        temperature: f64,
    },
    EpisodeEnded {
        person: String,
        steps: u32,
        total_reward: f64,
        reason: EndReason,
    },
}

#[derive(Debug, Clone, PartialEq)]
struct Pending {
    state: MotionState,
    action: EngageAction,
    started_at: f64,
}

/// The episode under way.
#[derive(Debug, Clone, PartialEq)]
pub struct Episode {
    /// The id the recogniser gave.
    pub seen_as: String,
    /// The table it learns into (the id itself, or [`GUEST`]).
    pub person: String,
    pub state: MotionState,
    pub steps: u32,
    pub total_reward: f64,
    pending: Option<Pending>,
}

impl Episode {
    /// The action under way, if any.
    pub fn current_action(&self) -> Option<EngageAction> {
        self.pending.as_ref().map(|p| p.action)
    }
}

/// The engagement learner: one table per person, softmax selection, Q-learning on head pats.
#[derive(Debug, Clone)]
pub struct EngagementLearner {
    cfg: EngagementConfig,
    persons: BTreeMap<String, PersonModel>,
    episode: Option<Episode>,
    paused: bool,
    frozen: bool,
}

impl EngagementLearner {
    /// A learner with a fresh table for every registered person (and the guest table when used).
    pub fn new(cfg: EngagementConfig) -> Self {
        let mut persons = BTreeMap::new();
        for id in &cfg.persons {
            persons.insert(id.clone(), PersonModel::new(&cfg));
        }
        if cfg.unknown_person == UnknownPerson::Guest {
            persons.insert(GUEST.to_string(), PersonModel::new(&cfg));
        }
        EngagementLearner { cfg, persons, episode: None, paused: false, frozen: false }
    }

    pub fn config(&self) -> &EngagementConfig {
        &self.cfg
    }

    /// Registers a person (a fresh table) unless already known; true when newly registered.
    pub fn register(&mut self, id: &str) -> Result<bool, PersonIdError> {
        validate_person_id(id)?;
        if self.persons.contains_key(id) {
            return Ok(false);
        }
        self.persons.insert(id.to_string(), PersonModel::new(&self.cfg));
        Ok(true)
    }

    /// Replaces a person's model (a table loaded from disk). The id is `GUEST` or a valid id.
    pub fn insert_model(&mut self, id: &str, model: PersonModel) -> Result<(), PersonIdError> {
        if id != GUEST {
            validate_person_id(id)?;
        }
        self.persons.insert(id.to_string(), model);
        Ok(())
    }

    pub fn model(&self, id: &str) -> Option<&PersonModel> {
        self.persons.get(id)
    }

    pub fn models(&self) -> impl Iterator<Item = (&String, &PersonModel)> {
        self.persons.iter()
    }

    /// Forgets everything learned: every known person gets a fresh table and temperature.
    pub fn reset(&mut self) {
        for m in self.persons.values_mut() {
            *m = PersonModel::new(&self.cfg);
        }
        if let Some(e) = &mut self.episode {
            e.pending = None;
        }
    }

    pub fn episode(&self) -> Option<&Episode> {
        self.episode.as_ref()
    }

    pub fn is_paused(&self) -> bool {
        self.paused
    }

    pub fn is_frozen(&self) -> bool {
        self.frozen
    }

    /// Frozen: exploit only (greedy actions), no learning, no temperature change.
    pub fn set_frozen(&mut self, frozen: bool) {
        self.frozen = frozen;
    }

    /// Which table a recognised id engages, or `None` when it is not engaged at all.
    fn table_for(&mut self, id: &str) -> Option<String> {
        if self.persons.contains_key(id) && id != GUEST {
            return Some(id.to_string());
        }
        match self.cfg.unknown_person {
            UnknownPerson::Guest => Some(GUEST.to_string()),
            UnknownPerson::Ignore => None,
            UnknownPerson::Register => self.register(id).ok().map(|_| id.to_string()),
        }
    }

    /// Handles one input at time `now`, then advances: closes a step whose reward window has
    /// passed, and chooses the next action when none is under way.
    pub fn handle<R: Rng + ?Sized>(&mut self, input: Input, now: f64, rng: &mut R, out: &mut Vec<Event>) {
        match input {
            Input::PersonSeen(id) => {
                if self.episode.is_none() && !self.paused && validate_person_id(&id).is_ok() {
                    if let Some(person) = self.table_for(&id) {
                        out.push(Event::EpisodeStarted { person: person.clone() });
                        self.episode = Some(Episode {
                            seen_as: id,
                            person,
                            state: MotionState::Inactive,
                            steps: 0,
                            total_reward: 0.0,
                            pending: None,
                        });
                    }
                }
            }
            Input::PersonLost(id) => {
                if self.episode.as_ref().is_some_and(|e| e.seen_as == id) {
                    self.end_episode(EndReason::PersonLost, out);
                }
            }
            Input::HeadPat => {
                let window = self.cfg.action_duration + self.cfg.reward_window;
                let in_window = self
                    .episode
                    .as_ref()
                    .and_then(|e| e.pending.as_ref())
                    .is_some_and(|p| now >= p.started_at && now - p.started_at <= window);
                if in_window && !self.paused {
                    self.complete_step(true, out);
                }
            }
            Input::BodyPat => {
                if let (Some(e), false, false) = (&self.episode, self.paused, self.frozen) {
                    let mut s = self.softmax(self.persons[&e.person].temperature);
                    s.discount();
                    let model = self.persons.get_mut(&e.person).expect("episode person has a model");
                    model.temperature = s.temperature;
                    out.push(Event::TemperatureDiscounted { person: e.person.clone(), temperature: s.temperature });
                }
            }
            Input::EndSignal => {
                if self.episode.is_some() {
                    self.end_episode(EndReason::EndSignal, out);
                }
            }
            Input::Pause => {
                self.paused = true;
                // The action under way is abandoned unlearned: the robot is leaving to charge.
                if let Some(e) = &mut self.episode {
                    e.pending = None;
                }
            }
            Input::Resume => self.paused = false,
            Input::Tick => {}
        }
        self.advance(now, rng, out);
    }

    /// Time at which the step under way times out unrewarded, if one is.
    pub fn deadline(&self) -> Option<f64> {
        let p = self.episode.as_ref()?.pending.as_ref()?;
        Some(p.started_at + self.cfg.action_duration + self.cfg.reward_window)
    }

    fn advance<R: Rng + ?Sized>(&mut self, now: f64, rng: &mut R, out: &mut Vec<Event>) {
        if self.paused || self.episode.is_none() {
            return;
        }
        if self.deadline().is_some_and(|d| now > d) {
            self.complete_step(false, out);
        }
        let e = self.episode.as_mut().expect("checked above");
        if e.pending.is_some() {
            return;
        }
        let model = &self.persons[&e.person];
        let probabilities = model.probabilities(e.state);
        let index =
            if self.frozen { model.table.greedy(e.state as usize) } else { crate::policy::sample(&probabilities, rng) };
        let action = EngageAction::from_index(index).expect("three actions");
        e.pending = Some(Pending { state: e.state, action, started_at: now });
        out.push(Event::ActionChosen {
            person: e.person.clone(),
            state: e.state,
            action,
            probabilities,
            temperature: model.temperature,
        });
    }

    fn complete_step(&mut self, rewarded: bool, out: &mut Vec<Event>) {
        let reward = if rewarded { self.cfg.head_pat_reward } else { 0.0 };
        let updated = !self.frozen && (rewarded || self.cfg.learn_unrewarded_steps);
        let Some(e) = self.episode.as_mut() else {
            return;
        };
        let Some(p) = e.pending.take() else { return };
        let next_state = p.action.motion();
        e.state = next_state;
        e.steps += 1;
        e.total_reward += reward;
        let model = self.persons.get_mut(&e.person).expect("episode person has a model");
        model.steps += 1;
        if updated {
            model.table.update(
                p.state as usize,
                p.action as usize,
                reward,
                Some(next_state as usize),
                self.cfg.learning_rate,
                self.cfg.discount,
            );
        }
        out.push(Event::StepEnded {
            person: e.person.clone(),
            state: p.state,
            action: p.action,
            reward,
            next_state,
            updated,
            q: model.table.get(p.state as usize, p.action as usize),
        });
    }

    /// Ends the episode. The action under way when the user ends it is not learned from: the end
    /// signal says the person is done, not that the action was bad.
    fn end_episode(&mut self, reason: EndReason, out: &mut Vec<Event>) {
        if let Some(e) = self.episode.take() {
            if let Some(m) = self.persons.get_mut(&e.person) {
                m.episodes += 1;
            }
            out.push(Event::EpisodeEnded { person: e.person, steps: e.steps, total_reward: e.total_reward, reason });
        }
    }

    fn softmax(&self, temperature: f64) -> Softmax {
        Softmax { temperature, discount: self.cfg.temperature_discount, min_temperature: self.cfg.min_temperature }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

    fn learner(policy: UnknownPerson) -> EngagementLearner {
        EngagementLearner::new(EngagementConfig {
            persons: vec!["alice".into(), "bob".into()],
            unknown_person: policy,
            ..Default::default()
        })
    }

    fn chosen(out: &[Event]) -> Option<EngageAction> {
        out.iter().rev().find_map(|e| match e {
            Event::ActionChosen { action, .. } => Some(*action),
            _ => None,
        })
    }

    #[test]
    fn episode_flow_and_head_pat_update() {
        let mut l = learner(UnknownPerson::Ignore);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
        let mut out = vec![];
        l.handle(Input::PersonSeen("alice".into()), 0.0, &mut rng, &mut out);
        assert_eq!(out[0], Event::EpisodeStarted { person: "alice".into() });
        let a = chosen(&out).expect("an action is chosen at once");
        out.clear();
        l.handle(Input::HeadPat, 1.0, &mut rng, &mut out);
        match &out[0] {
            Event::StepEnded { state, action, reward, q, .. } => {
                assert_eq!((*state, *action, *reward), (MotionState::Inactive, a, 10.0));
                assert_eq!(*q, 5.0); // 0 + 0.5 * (10 + 0.9 * 0 - 0)
            }
            e => panic!("{e:?}"),
        }
        // The next action is chosen right after the pat, from the new motion state.
        assert!(matches!(out[1], Event::ActionChosen { state, .. } if state == a.motion()));
        assert_eq!(l.model("alice").unwrap().table.get(0, a as usize), 5.0);
        assert!(l.model("bob").unwrap().table.rows().flatten().all(|v| *v == 0.0));
    }

    #[test]
    fn unrewarded_step_times_out_with_zero() {
        let mut l = learner(UnknownPerson::Ignore);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(2);
        let mut out = vec![];
        l.handle(Input::PersonSeen("bob".into()), 0.0, &mut rng, &mut out);
        let deadline = l.deadline().unwrap();
        assert_eq!(deadline, 5.5);
        out.clear();
        l.handle(Input::Tick, 5.5, &mut rng, &mut out);
        assert!(out.is_empty(), "still inside the window: {out:?}");
        l.handle(Input::Tick, 5.6, &mut rng, &mut out);
        assert!(matches!(out[0], Event::StepEnded { reward, updated: false, .. } if reward == 0.0));
        // A late pat for the finished step is not a reward for it: the new action has just begun,
        // so the pat counts for the new one.
        out.clear();
        l.handle(Input::HeadPat, 5.7, &mut rng, &mut out);
        assert!(matches!(out[0], Event::StepEnded { reward, updated: true, .. } if reward == 10.0));
    }

    #[test]
    fn body_pat_discounts_temperature_and_end_signal_ends() {
        let mut l = learner(UnknownPerson::Ignore);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
        let mut out = vec![];
        l.handle(Input::BodyPat, 0.0, &mut rng, &mut out);
        assert!(out.is_empty(), "no episode, nothing to discount");
        l.handle(Input::PersonSeen("alice".into()), 0.0, &mut rng, &mut out);
        l.handle(Input::BodyPat, 0.5, &mut rng, &mut out);
        assert_eq!(l.model("alice").unwrap().temperature, 90.0);
        out.clear();
        l.handle(Input::EndSignal, 1.0, &mut rng, &mut out);
        assert_eq!(
            out,
            vec![Event::EpisodeEnded {
                person: "alice".into(),
                steps: 0,
                total_reward: 0.0,
                reason: EndReason::EndSignal
            }]
        );
        assert!(l.episode().is_none());
        assert_eq!(l.model("alice").unwrap().episodes, 1);
        // The abandoned action taught nothing.
        assert!(l.model("alice").unwrap().table.rows().flatten().all(|v| *v == 0.0));
    }

    #[test]
    fn unknown_faces_never_touch_known_tables() {
        for policy in [UnknownPerson::Guest, UnknownPerson::Ignore, UnknownPerson::Register] {
            let mut l = learner(policy);
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(4);
            let mut out = vec![];
            l.handle(Input::PersonSeen("stranger".into()), 0.0, &mut rng, &mut out);
            for t in 1..50 {
                l.handle(Input::HeadPat, t as f64, &mut rng, &mut out);
                l.handle(Input::BodyPat, t as f64, &mut rng, &mut out);
            }
            for id in ["alice", "bob"] {
                let m = l.model(id).unwrap();
                assert!(m.table.rows().flatten().all(|v| *v == 0.0), "{policy:?}");
                assert_eq!(m.temperature, 100.0);
            }
            let learned_into = match policy {
                UnknownPerson::Guest => Some(GUEST),
                UnknownPerson::Ignore => None,
                UnknownPerson::Register => Some("stranger"),
            };
            assert_eq!(l.episode().map(|e| e.person.as_str()), learned_into);
            if let Some(id) = learned_into {
                assert!(l.model(id).unwrap().table.rows().flatten().any(|v| *v > 0.0));
            }
        }
    }

    #[test]
    fn bad_ids_are_refused() {
        let mut l = learner(UnknownPerson::Register);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
        let mut out = vec![];
        for id in ["", "../etc", "a b", "_guest", ".hidden", &"x".repeat(65)] {
            l.handle(Input::PersonSeen(id.to_string()), 0.0, &mut rng, &mut out);
            assert!(out.is_empty() && l.episode().is_none(), "{id:?}");
        }
        assert_eq!(validate_person_id("../etc"), Err(PersonIdError::BadCharacter('/')));
    }

    #[test]
    fn pause_stops_actions_and_learning() {
        let mut l = learner(UnknownPerson::Ignore);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(6);
        let mut out = vec![];
        l.handle(Input::PersonSeen("alice".into()), 0.0, &mut rng, &mut out);
        out.clear();
        l.handle(Input::Pause, 0.1, &mut rng, &mut out);
        for t in 1..20 {
            for i in [Input::HeadPat, Input::BodyPat, Input::Tick] {
                l.handle(i, t as f64, &mut rng, &mut out);
            }
        }
        assert!(out.is_empty(), "{out:?}");
        assert_eq!(l.model("alice").unwrap().temperature, 100.0);
        l.handle(Input::Resume, 30.0, &mut rng, &mut out);
        assert!(chosen(&out).is_some());
    }

    #[test]
    fn frozen_exploits_and_learns_nothing() {
        let mut l = learner(UnknownPerson::Ignore);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
        let mut m = PersonModel::new(l.config());
        m.table.set(MotionState::Inactive as usize, EngageAction::DetectFace as usize, 1.0);
        l.insert_model("alice", m.clone()).unwrap();
        l.set_frozen(true);
        let mut out = vec![];
        l.handle(Input::PersonSeen("alice".into()), 0.0, &mut rng, &mut out);
        assert_eq!(chosen(&out), Some(EngageAction::DetectFace));
        for t in 1..20 {
            l.handle(Input::HeadPat, t as f64, &mut rng, &mut out);
            l.handle(Input::BodyPat, t as f64, &mut rng, &mut out);
        }
        assert_eq!(l.model("alice").unwrap().temperature, 100.0);
        assert_eq!(l.model("alice").unwrap().table, m.table);
    }
}
