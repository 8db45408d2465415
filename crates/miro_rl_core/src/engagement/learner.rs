//! The engagement learner: one table per person, softmax selection, Q-learning on head pats.

use std::collections::BTreeMap;

use rand::Rng;
use serde::Serialize;

use super::config::{EngagementConfig, UnknownPerson, GUEST};
use super::person::{validate_person_id, PersonIdError, PersonModel};
use super::{EngageAction, MotionState, N_ACTIONS};
use crate::policy::Softmax;
use crate::time::{Clocked, RosTime};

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
    started_at: RosTime,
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
    /// When the person was last seen.
    pub last_seen: RosTime,
    pending: Option<Pending>,
    /// The last step, when it timed out unrewarded: a head pat stamped inside its window that
    /// comes in late (after the next action began) is still credited to it.
    timed_out: Option<TimedOut>,
}

/// A step that timed out unrewarded, and its table cell's value before that.
#[derive(Debug, Clone, PartialEq)]
struct TimedOut {
    step: Pending,
    q_before: f64,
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
    /// The table of the latest episode, kept after it ends.
    last_person: Option<String>,
    paused: bool,
    frozen: bool,
    /// The learner's time: the latest input time handed to it (it never goes back).
    clock: Option<RosTime>,
}

/// The name a stranger (a face the recogniser matched to no one, [`GUEST`]) is registered
/// under with [`UnknownPerson::Register`]: `stranger-1`, `stranger-2`, ... (the first free one).
pub const STRANGER_PREFIX: &str = "stranger-";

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
        EngagementLearner { cfg, persons, episode: None, last_person: None, paused: false, frozen: false, clock: None }
    }

    /// The learner's time: the latest input time handed to it (`None`: no input yet).
    pub fn clock(&self) -> Option<RosTime> {
        self.clock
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

    /// The person of the episode under way, else of the latest one.
    pub fn last_person(&self) -> Option<&str> {
        self.episode.as_ref().map(|e| e.person.as_str()).or(self.last_person.as_deref())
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

    /// Which table a recognised id engages, or `None` when it is not engaged at all. A person
    /// with a table engages it. A stranger ([`GUEST`]) follows `unknown_person`: the shared guest
    /// table, nothing, or a table of their own under the first free [`STRANGER_PREFIX`] name. A
    /// named person without a table (enrolled, but not in `persons`) is no stranger: they get a
    /// table of their own, except under `ignore`; they never learn into the guest table.
    fn table_for(&mut self, id: &str) -> Option<String> {
        if self.persons.contains_key(id) && id != GUEST {
            return Some(id.to_string());
        }
        match (self.cfg.unknown_person, id == GUEST) {
            (UnknownPerson::Ignore, _) => None,
            (UnknownPerson::Guest, true) => Some(GUEST.to_string()),
            (UnknownPerson::Register, true) => {
                let free = (1..).map(|n| format!("{STRANGER_PREFIX}{n}")).find(|n| !self.persons.contains_key(n))?;
                self.register(&free).ok().map(|_| free)
            }
            (UnknownPerson::Guest | UnknownPerson::Register, false) => self.register(id).ok().map(|_| id.to_string()),
        }
    }

    /// Handles one input that happened at `now` (ROS time): first ends the episode if its person
    /// has not been seen for `person_timeout`, then takes the input, then advances: closes a step
    /// whose reward window has passed, and chooses the next action when none is under way. The
    /// learner's own time never goes back: an input older than one already handled (a late one)
    /// is handled at the latest time seen, except that a head pat rewards the step its own stamp
    /// falls in (a late pat from before the step under way began rewards the step before, when
    /// that one timed out unrewarded; otherwise nothing). An input at a time
    /// that is not a finite number is refused: nothing changes, nothing is learned.
    pub fn handle<R: Rng + ?Sized>(&mut self, input: Input, now: RosTime, rng: &mut R, out: &mut Vec<Event>) {
        if !now.secs().is_finite() {
            return;
        }
        let at = now;
        let now = match self.clock {
            Some(c) if c > now => c,
            _ => now,
        };
        self.clock = Some(now);
        if self.episode.as_ref().is_some_and(|e| now > e.last_seen + self.cfg.person_timeout) {
            self.end_episode(EndReason::PersonLost, out);
        }
        match input {
            Input::PersonSeen(id) => match &mut self.episode {
                Some(e) if e.seen_as == id => e.last_seen = if now > e.last_seen { now } else { e.last_seen },
                Some(_) => {}
                // `_guest` is a recogniser's word for a face that matches no one enrolled.
                None if !self.paused && (id == GUEST || validate_person_id(&id).is_ok()) => {
                    if let Some(person) = self.table_for(&id) {
                        out.push(Event::EpisodeStarted { person: person.clone() });
                        self.last_person = Some(person.clone());
                        self.episode = Some(Episode {
                            seen_as: id,
                            person,
                            state: MotionState::Inactive,
                            steps: 0,
                            total_reward: 0.0,
                            last_seen: now,
                            pending: None,
                            timed_out: None,
                        });
                    }
                }
                None => {}
            },
            Input::PersonLost(id) => {
                if self.episode.as_ref().is_some_and(|e| e.seen_as == id) {
                    self.end_episode(EndReason::PersonLost, out);
                }
            }
            // A head pat rewards the step whose window its stamp falls in: the one under way, or
            // (a pat that came in late) the one before it, if that one timed out unrewarded.
            Input::HeadPat => {
                let window = self.cfg.action_duration + self.cfg.reward_window;
                let falls_in = |p: &Pending| at >= p.started_at && at - p.started_at <= window;
                let e = self.episode.as_ref().filter(|_| !self.paused);
                if e.and_then(|e| e.pending.as_ref()).is_some_and(falls_in) {
                    self.complete_step(true, out);
                } else if e.and_then(|e| e.timed_out.as_ref()).is_some_and(|t| falls_in(&t.step)) {
                    self.credit_timed_out(out);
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

    /// The next time at which the learner acts with no input: the step under way times out
    /// unrewarded, or the episode's person counts as gone. Past it, call [`Self::handle`] with
    /// [`Input::Tick`]; `None`: nothing is pending (wait for input).
    pub fn deadline(&self) -> Option<RosTime> {
        let e = self.episode.as_ref()?;
        let lost = e.last_seen + self.cfg.person_timeout;
        Some(self.step_deadline().map_or(lost, |d| d.earliest(lost)))
    }

    /// Time at which the step under way times out unrewarded, if one is.
    pub fn step_deadline(&self) -> Option<RosTime> {
        let p = self.episode.as_ref()?.pending.as_ref()?;
        Some(p.started_at + self.cfg.action_duration + self.cfg.reward_window)
    }

    fn advance<R: Rng + ?Sized>(&mut self, now: RosTime, rng: &mut R, out: &mut Vec<Event>) {
        if self.paused || self.episode.is_none() {
            return;
        }
        if self.step_deadline().is_some_and(|d| now > d) {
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
        let q_before = model.table.get(p.state as usize, p.action as usize);
        e.timed_out = (!rewarded).then(|| TimedOut { step: p.clone(), q_before });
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

    /// A late head pat for the step that timed out unrewarded: the step is learned as if the pat
    /// had come in time (its cell back to its value before the unrewarded update, if there was
    /// one, then the rewarded update); the action under way is not touched.
    fn credit_timed_out(&mut self, out: &mut Vec<Event>) {
        let reward = self.cfg.head_pat_reward;
        let updated = !self.frozen;
        let Some(e) = self.episode.as_mut() else { return };
        let Some(TimedOut { step: p, q_before }) = e.timed_out.take() else { return };
        e.total_reward += reward;
        let next_state = p.action.motion();
        let model = self.persons.get_mut(&e.person).expect("episode person has a model");
        if updated {
            model.table.set(p.state as usize, p.action as usize, q_before);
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
