//! engagement_learner: the engagement level. Follows recognised persons, touch events and the
//! energy decision; chooses actions by softmax from the person's own table; learns from head
//! pats; keeps one table per person.
//!
//! Subscribes `person` (miro_rl_msgs/Person), `touch` (miro_rl_msgs/TouchEvent),
//! `energy/decision` (EnergyDecision: go_to_dock pauses engagement, play resumes it).
//! Publishes `engagement/action` (EngagementAction), `engagement/status` (EngagementStatus, latched).
//! Services `~save`, `~reset` (std_srvs/Trigger), `~freeze` (std_srvs/SetBool).

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use miro_rl_core::engagement::{
    self, validate_person_id, EngagementConfig, EngagementLearner, Event, Input, MotionState, PersonModel, GUEST,
};
use miro_rl_core::table_file::TableKind;
use miro_rl_nodes::common::{self, latched, param, trigger, Clock, SaveTimer, StartError};
use miro_rl_nodes::msgs::{miro_rl_msgs, std_srvs};
use miro_rl_store::{load_table, person_table_name, person_tables, save_table};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use rosrust::{ros_info, ros_warn, ros_warn_throttle};

struct Node {
    learner: EngagementLearner,
    rng: Xoshiro256PlusPlus,
    clock: Clock,
    dir: PathBuf,
    seen: BTreeMap<String, f64>,
    person_timeout: f64,
    seq: u64,
    rejected: u64,
    last_person: Option<String>,
    out: Vec<Event>,
    action_pub: rosrust::Publisher<miro_rl_msgs::EngagementAction>,
    status_pub: rosrust::Publisher<miro_rl_msgs::EngagementStatus>,
}

impl Node {
    fn handle(&mut self, input: Input) {
        let now = self.clock.now();
        self.out.clear();
        let mut out = std::mem::take(&mut self.out);
        self.learner.handle(input, now, &mut self.rng, &mut out);
        let mut status = false;
        for e in &out {
            match e {
                Event::ActionChosen { person, state, action, probabilities, temperature } => {
                    self.seq += 1;
                    let msg = miro_rl_msgs::EngagementAction {
                        seq: self.seq,
                        person: person.clone(),
                        state: state.label().into(),
                        action: action.label().into(),
                        probabilities: probabilities.to_vec(),
                        temperature: *temperature,
                        ..Default::default()
                    };
                    if let Err(e) = self.action_pub.send(msg) {
                        ros_warn!("cannot publish the action: {e}");
                    }
                    status = true;
                }
                Event::EpisodeStarted { person } => {
                    ros_info!("episode started with {person}");
                    self.last_person = Some(person.clone());
                    status = true;
                }
                Event::EpisodeEnded { person, steps, total_reward, reason } => {
                    ros_info!("episode with {person} ended ({reason:?}) after {steps} steps, reward {total_reward}");
                    status = true;
                }
                Event::StepEnded { person, state, action, reward, updated, q, .. } => {
                    if *updated {
                        ros_info!("{person}: Q({}, {}) = {q:.2} after reward {reward}", state.label(), action.label());
                    }
                    status = true;
                }
                Event::TemperatureDiscounted { person, temperature } => {
                    ros_info!("{person}: temperature now {temperature:.3}");
                    status = true;
                }
            }
        }
        self.out = out;
        if status {
            self.publish_status();
        }
    }

    fn on_person(&mut self, m: miro_rl_msgs::Person) {
        if let Err(e) = validate_person_id(&m.id) {
            self.rejected += 1;
            ros_warn_throttle!(5.0, "ignoring person message: {e} ({} refused so far)", self.rejected);
            return;
        }
        if !(m.confidence.is_finite() && (0.0..=1.0).contains(&m.confidence)) {
            self.rejected += 1;
            ros_warn_throttle!(5.0, "ignoring person {}: confidence {} is outside [0, 1]", m.id, m.confidence);
            return;
        }
        self.seen.insert(m.id.clone(), self.clock.now());
        self.handle(Input::PersonSeen(m.id));
    }

    fn on_touch(&mut self, kind: &str) {
        let input = match kind {
            "head_pat" => Input::HeadPat,
            "body_pat" => Input::BodyPat,
            "end_signal" => Input::EndSignal,
            other => {
                self.rejected += 1;
                ros_warn_throttle!(5.0, "ignoring touch event of unknown kind {other:?}");
                return;
            }
        };
        self.handle(input);
    }

    fn tick(&mut self) {
        let now = self.clock.now();
        let gone: Vec<String> =
            self.seen.iter().filter(|(_, t)| now - **t > self.person_timeout).map(|(id, _)| id.clone()).collect();
        for id in gone {
            self.seen.remove(&id);
            self.handle(Input::PersonLost(id));
        }
        self.handle(Input::Tick);
    }

    fn save(&self) -> Result<String, String> {
        let cfg = self.learner.config();
        let mut n = 0;
        for (id, m) in self.learner.models() {
            let f = m.table_file(id, cfg);
            save_table(&self.dir.join(person_table_name(id)), &f).map_err(|e| e.to_string())?;
            n += 1;
        }
        Ok(format!("saved {n} tables in {}", self.dir.display()))
    }

    fn publish_status(&self) {
        let episode = self.learner.episode();
        let person = episode.map(|e| e.person.clone()).or_else(|| self.last_person.clone());
        let model = person.as_deref().and_then(|p| self.learner.model(p));
        let mut q = vec![];
        let mut probabilities = vec![];
        if let Some(m) = model {
            for s in MotionState::ALL {
                q.extend_from_slice(m.table.row(s as usize));
                probabilities.extend_from_slice(&m.probabilities(s));
            }
        }
        let msg = miro_rl_msgs::EngagementStatus {
            person: episode.map(|e| e.person.clone()).unwrap_or_default(),
            state: episode.map_or(MotionState::Inactive, |e| e.state).label().into(),
            action: episode.and_then(|e| e.current_action()).map(|a| a.label().to_string()).unwrap_or_default(),
            paused: self.learner.is_paused(),
            frozen: self.learner.is_frozen(),
            episode_steps: episode.map_or(0, |e| e.steps),
            temperature: model.map_or(f64::NAN, |m| m.temperature),
            states: engagement::state_labels(),
            actions: engagement::action_labels(),
            q,
            probabilities,
            persons: self.learner.models().map(|(id, _)| id.clone()).collect(),
            rejected_inputs: self.rejected,
            ..Default::default()
        };
        let _ = self.status_pub.send(msg);
    }
}

fn load_models(learner: &mut EngagementLearner, dir: &std::path::Path) -> Result<(), StartError> {
    for id in person_tables(dir)? {
        if id != GUEST && validate_person_id(&id).is_err() {
            ros_warn!("skipping {}: not a valid person id", person_table_name(&id));
            continue;
        }
        let path = dir.join(person_table_name(&id));
        let (file, table) =
            load_table(&path, TableKind::Engagement, &engagement::state_labels(), &engagement::action_labels())
                .map_err(|e| StartError(format!("{e}; move or repair it")))?;
        if file.person.as_deref() != Some(id.as_str()) {
            return Err(StartError(format!(
                "{}: refused: the table belongs to {:?}, not {id:?} (the file was left untouched)",
                path.display(),
                file.person
            )));
        }
        let model = PersonModel::from_table_file(&file, table, learner.config());
        ros_info!("loaded the table of {id} ({} episodes, temperature {:.3})", model.episodes, model.temperature);
        learner.insert_model(&id, model)?;
    }
    Ok(())
}

fn main() {
    common::run("engagement_learner", || {
        let cfg: EngagementConfig = common::config_section("~engagement", "engagement")?;
        let dir = common::data_dir()?;
        let seed: u64 = param::<i64>("~seed", 0)?.max(0) as u64;
        let save_period: f64 = param("~save_period", 60.0)?;
        let person_timeout: f64 = param("~person_timeout", 1.0)?;
        let tick_rate: f64 = param("~tick_rate", 20.0)?;
        let status_rate: f64 = param("~status_rate", 1.0)?;
        let mut learner = EngagementLearner::new(cfg);
        load_models(&mut learner, &dir)?;
        let node = Arc::new(Mutex::new(Node {
            learner,
            rng: Xoshiro256PlusPlus::seed_from_u64(seed),
            clock: Clock::start(),
            dir,
            seen: BTreeMap::new(),
            person_timeout,
            seq: 0,
            rejected: 0,
            last_person: None,
            out: Vec::new(),
            action_pub: rosrust::publish("engagement/action", 10)?,
            status_pub: latched("engagement/status")?,
        }));
        {
            let n = node.lock().unwrap();
            n.save().map_err(StartError)?;
            n.publish_status();
        }
        let n = node.clone();
        let _person = rosrust::subscribe("person", 10, move |m: miro_rl_msgs::Person| n.lock().unwrap().on_person(m))?;
        let n = node.clone();
        let _touch =
            rosrust::subscribe("touch", 50, move |m: miro_rl_msgs::TouchEvent| n.lock().unwrap().on_touch(&m.kind))?;
        let n = node.clone();
        let _energy = rosrust::subscribe("energy/decision", 10, move |m: miro_rl_msgs::EnergyDecision| {
            let input = if m.action == "go_to_dock" { Input::Pause } else { Input::Resume };
            let mut n = n.lock().unwrap();
            if (input == Input::Pause) != n.learner.is_paused() {
                ros_info!(
                    "energy level says {}: engagement {}",
                    m.action,
                    if input == Input::Pause { "paused" } else { "resumed" }
                );
            }
            n.handle(input);
        })?;
        let n = node.clone();
        let _save = rosrust::service::<std_srvs::Trigger, _>("~save", move |_| Ok(trigger(n.lock().unwrap().save())))?;
        let n = node.clone();
        let _reset = rosrust::service::<std_srvs::Trigger, _>("~reset", move |_| {
            let mut n = n.lock().unwrap();
            n.learner.reset();
            ros_info!("reset: every table is fresh");
            let r = n.save();
            n.publish_status();
            Ok(trigger(r))
        })?;
        let n = node.clone();
        let _freeze = rosrust::service::<std_srvs::SetBool, _>("~freeze", move |req| {
            let mut n = n.lock().unwrap();
            n.learner.set_frozen(req.data);
            ros_info!("learning {}", if req.data { "frozen: exploit only" } else { "unfrozen" });
            n.publish_status();
            Ok(std_srvs::SetBoolRes { success: true, message: format!("frozen = {}", req.data) })
        })?;
        let clock = Clock::start();
        let mut saves = SaveTimer::new(save_period);
        let mut status = SaveTimer::new(1.0 / status_rate.clamp(0.1, 50.0));
        let period = Duration::from_secs_f64(1.0 / tick_rate.clamp(1.0, 1000.0));
        while rosrust::is_ok() {
            std::thread::sleep(period);
            let mut n = node.lock().unwrap();
            n.tick();
            let now = clock.now();
            if status.due(now) {
                n.publish_status();
            }
            if saves.due(now) {
                if let Err(e) = n.save() {
                    ros_warn!("periodic save failed: {e}");
                }
            }
        }
        let n = node.lock().unwrap();
        match n.save() {
            Ok(m) => {
                ros_info!("shutting down: {m}");
            }
            Err(e) => {
                ros_warn!("shutting down: save failed: {e}");
            }
        }
        Ok(())
    });
}
