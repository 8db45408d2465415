//! engagement_learner: the engagement level. Follows recognised persons, touch events and the
//! energy decision; chooses actions by softmax from the person's own table; learns from head
//! pats; keeps one table per person. Everything it decides is
//! `miro_rl_core::engagement::EngagementLearner`'s; this file is wiring. Between inputs it
//! sleeps until the learner's `deadline()` (a step timing out, a person counting as gone), the
//! next status report or the next save.
//!
//! Subscribes `person` (miro_rl_msgs/Person), `touch` (miro_rl_msgs/TouchEvent),
//! `energy/decision` (EnergyDecision: go_to_dock pauses engagement, play resumes it).
//! Publishes `engagement/action` (EngagementAction), `engagement/status` (EngagementStatus, latched).
//! Services `~save`, `~reset` (std_srvs/Trigger), `~freeze` (std_srvs/SetBool).

use std::path::{Path, PathBuf};

use miro_e::touch::TouchEvent;
use miro_rl_core::energy::EnergyAction;
use miro_rl_core::engagement::{
    self, validate_person_id, EngagementConfig, EngagementLearner, Event, Input, MotionState, PersonModel, GUEST,
};
use miro_rl_core::error::Chain;
use miro_rl_core::table_file::TableKind;
use miro_rl_nodes::common::{self, param, set_bool, trigger, Clock, Every, Refusals, Shared, StartError, Topic};
use miro_rl_nodes::msgs::{miro_rl_msgs, std_srvs};
use miro_rl_store::{load_table, person_table_name, person_tables, save_table, StoreError};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use rosrust::{ros_info, ros_warn};

struct Node {
    learner: EngagementLearner,
    rng: Xoshiro256PlusPlus,
    clock: Clock,
    dir: PathBuf,
    seq: u64,
    refused: Refusals,
    out: Vec<Event>,
    action_pub: Topic<miro_rl_msgs::EngagementAction>,
    status_pub: Topic<miro_rl_msgs::EngagementStatus>,
}

impl Node {
    /// Hands `input` to the learner now and publishes what it answers.
    fn handle(&mut self, input: Input) {
        let now = self.clock.now();
        let mut out = std::mem::take(&mut self.out);
        out.clear();
        self.learner.handle(input, now, &mut self.rng, &mut out);
        for e in &out {
            match e {
                Event::ActionChosen { person, state, action, probabilities, temperature } => {
                    self.seq += 1;
                    self.action_pub.send(miro_rl_msgs::EngagementAction {
                        seq: self.seq,
                        person: person.clone(),
                        state: state.label().into(),
                        action: action.label().into(),
                        probabilities: probabilities.to_vec(),
                        temperature: *temperature,
                        ..Default::default()
                    });
                }
                Event::EpisodeStarted { person } => {
                    ros_info!("episode started with {person}");
                }
                Event::EpisodeEnded { person, steps, total_reward, reason } => {
                    ros_info!("episode with {person} ended ({reason:?}) after {steps} steps, reward {total_reward}");
                }
                Event::StepEnded { person, state, action, reward, updated: true, q, .. } => {
                    ros_info!("{person}: Q({state}, {action}) = {q:.2} after reward {reward}");
                }
                Event::StepEnded { .. } => {}
                Event::TemperatureDiscounted { person, temperature } => {
                    ros_info!("{person}: temperature now {temperature:.3}");
                }
            }
        }
        if !out.is_empty() {
            self.publish_status();
        }
        self.out = out;
    }

    fn on_person(&mut self, m: miro_rl_msgs::Person) {
        // `_guest` is the recogniser's word for a face that matches no one enrolled.
        let valid = if m.id == GUEST { Ok(()) } else { validate_person_id(&m.id) };
        if let Err(e) = valid {
            self.refused.refuse(format_args!("person message: {e}"));
        } else if !(m.confidence.is_finite() && (0.0..=1.0).contains(&m.confidence)) {
            self.refused.refuse(format_args!("person {}: confidence {} is outside [0, 1]", m.id, m.confidence));
        } else {
            self.handle(Input::PersonSeen(m.id));
        }
    }

    fn on_touch(&mut self, kind: &str) {
        match kind.parse::<TouchEvent>() {
            Ok(e) => self.handle(e.into()),
            Err(_) => self.refused.refuse(format_args!("touch event of unknown kind {kind:?}")),
        }
    }

    fn on_energy(&mut self, action: &str) {
        let input = match action.parse::<EnergyAction>() {
            Ok(EnergyAction::GoToDock) => Input::Pause,
            Ok(EnergyAction::Play) => Input::Resume,
            Err(_) => return self.refused.refuse(format_args!("energy decision {action:?}")),
        };
        if (input == Input::Pause) != self.learner.is_paused() {
            let now = if input == Input::Pause { "paused" } else { "resumed" };
            ros_info!("energy level says {action}: engagement {now}");
        }
        self.handle(input);
    }

    fn save(&self) -> Result<String, StoreError> {
        let cfg = self.learner.config();
        for (id, m) in self.learner.models() {
            save_table(&self.dir.join(person_table_name(id)), &m.table_file(id, cfg))?;
        }
        Ok(format!("saved {} tables in {}", self.learner.models().count(), self.dir.display()))
    }

    fn reset(&mut self) -> Result<String, StoreError> {
        self.learner.reset();
        ros_info!("reset: every table is fresh");
        let saved = self.save();
        self.publish_status();
        saved
    }

    fn freeze(&mut self, frozen: bool) -> String {
        self.learner.set_frozen(frozen);
        ros_info!("learning {}", if frozen { "frozen: exploit only" } else { "unfrozen" });
        self.publish_status();
        format!("frozen = {frozen}")
    }

    fn publish_status(&self) {
        let l = &self.learner;
        let episode = l.episode();
        let model = l.last_person().and_then(|p| l.model(p));
        let mut q = vec![];
        let mut probabilities = vec![];
        if let Some(m) = model {
            for s in MotionState::ALL {
                q.extend_from_slice(m.table.row(s as usize));
                probabilities.extend_from_slice(&m.probabilities(s));
            }
        }
        self.status_pub.send(miro_rl_msgs::EngagementStatus {
            person: episode.map(|e| e.person.clone()).unwrap_or_default(),
            state: episode.map_or(MotionState::Inactive, |e| e.state).label().into(),
            action: episode.and_then(|e| e.current_action()).map(|a| a.label().to_string()).unwrap_or_default(),
            paused: l.is_paused(),
            frozen: l.is_frozen(),
            episode_steps: episode.map_or(0, |e| e.steps),
            temperature: model.map_or(f64::NAN, |m| m.temperature),
            states: engagement::state_labels(),
            actions: engagement::action_labels(),
            q,
            probabilities,
            persons: l.models().map(|(id, _)| id.clone()).collect(),
            rejected_inputs: self.refused.count(),
            ..Default::default()
        });
    }
}

/// Every person's table in `dir` into the learner. A table that does not load stops the node
/// (and is left as it is).
fn load_models(learner: &mut EngagementLearner, dir: &Path) -> Result<(), StartError> {
    for id in person_tables(dir)? {
        if id != GUEST && validate_person_id(&id).is_err() {
            ros_warn!("skipping {}: not a valid person id", person_table_name(&id));
            continue;
        }
        let path = dir.join(person_table_name(&id));
        let (file, table) =
            load_table(&path, TableKind::Engagement, &engagement::state_labels(), &engagement::action_labels())
                .map_err(|e| format!("{}; move or repair it", Chain(&e)))?;
        if file.person.as_deref() != Some(id.as_str()) {
            let owner = file.person;
            let path = path.display();
            return Err(format!(
                "{path}: refused: the table belongs to {owner:?}, not {id:?} (the file was left untouched)"
            )
            .into());
        }
        let model = PersonModel::from_table_file(&file, table, learner.config());
        ros_info!("loaded the table of {id} ({} episodes, temperature {:.3})", model.episodes, model.temperature);
        learner.insert_model(&id, model)?;
    }
    Ok(())
}

fn start() -> Result<(), StartError> {
    common::moved("~person_timeout", "~engagement/person_timeout")?;
    let cfg: EngagementConfig = common::config_section("~engagement", "engagement")?;
    let dir = common::data_dir()?;
    let seed = common::seed()?;
    let save_period: f64 = param("~save_period", 60.0)?;
    let status_rate: f64 = param("~status_rate", 1.0)?;
    let mut learner = EngagementLearner::new(cfg);
    load_models(&mut learner, &dir)?;
    let clock = Clock::start();
    let node = Shared::new(Node {
        learner,
        rng: Xoshiro256PlusPlus::seed_from_u64(seed),
        clock,
        dir,
        seq: 0,
        refused: Refusals::default(),
        out: Vec::new(),
        action_pub: Topic::new("engagement/action", 10)?,
        status_pub: Topic::latched("engagement/status")?,
    });
    {
        let n = node.lock();
        n.save()?;
        n.publish_status();
    }
    // Every callback wakes the main loop: the learner's deadline may have moved.
    let (n, w) = (node.clone(), node.clone());
    let _person = rosrust::subscribe("person", 10, move |m: miro_rl_msgs::Person| {
        n.lock().on_person(m);
        w.wake();
    })?;
    let (n, w) = (node.clone(), node.clone());
    let _touch = rosrust::subscribe("touch", 50, move |m: miro_rl_msgs::TouchEvent| {
        n.lock().on_touch(&m.kind);
        w.wake();
    })?;
    let (n, w) = (node.clone(), node.clone());
    let _energy = rosrust::subscribe("energy/decision", 10, move |m: miro_rl_msgs::EnergyDecision| {
        n.lock().on_energy(&m.action);
        w.wake();
    })?;
    let n = node.clone();
    let _save = rosrust::service::<std_srvs::Trigger, _>("~save", move |_| Ok(trigger(n.lock().save())))?;
    let (n, w) = (node.clone(), node.clone());
    let _reset = rosrust::service::<std_srvs::Trigger, _>("~reset", move |_| {
        let r = trigger(n.lock().reset());
        w.wake();
        Ok(r)
    })?;
    let (n, w) = (node.clone(), node.clone());
    let _freeze = rosrust::service::<std_srvs::SetBool, _>("~freeze", move |req| {
        let r = set_bool(n.lock().freeze(req.data));
        w.wake();
        Ok(r)
    })?;

    node.wake_on_shutdown();
    let mut saves = Every::new(save_period);
    let mut status = Every::new(1.0 / status_rate.clamp(0.1, 50.0));
    let mut n = node.lock();
    while rosrust::is_ok() {
        let now = clock.now();
        if n.learner.deadline().is_some_and(|d| now > d) {
            n.handle(Input::Tick);
        }
        if status.due(now) {
            n.publish_status();
        }
        if saves.due(now) {
            if let Err(e) = n.save() {
                ros_warn!("periodic save failed: {}", Chain(&e));
            }
        }
        // Sleep until the first of: the learner's deadline (just past it), the next status, the
        // next save; a callback or shutdown wakes it sooner.
        let wake = [n.learner.deadline().map(|d| d + 1e-3), status.next(), saves.next()]
            .into_iter()
            .flatten()
            .min_by(f64::total_cmp);
        n = node.wait(n, wake.map(|t| clock.instant(t)));
    }
    match n.save() {
        Ok(m) => {
            ros_info!("shutting down: {m}");
        }
        Err(e) => {
            ros_warn!("shutting down: save failed: {}", Chain(&e));
        }
    }
    Ok(())
}

fn main() {
    common::run("engagement_learner", start);
}
