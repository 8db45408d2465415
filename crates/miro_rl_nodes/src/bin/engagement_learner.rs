//! engagement_learner: the engagement level. Follows recognised persons, touch events and the
//! energy decision; chooses actions by softmax from the person's own table; learns from head
//! pats; keeps one table per person. Everything it decides is
//! `miro_rl_core::engagement::EngagementLearner`'s; this file is wiring. Between inputs it
//! sleeps until the learner's `deadline()` (a step timing out, a person counting as gone), the
//! next input due, the next status report or the next save.
//!
//! Time: the learner runs on ROS time (`/use_sim_time` honoured). Each input is handed to it at
//! its header stamp (the arrival time when the stamp is 0), in stamp order across the three
//! topics, once ROS time has passed the stamp by `~reorder_window` (default 0.1 s); a deadline
//! is handed on as a tick at the deadline itself, in the same order. So what it decides depends
//! only on the stamped inputs, not on which subscriber thread ran first, and a `rosbag play
//! --clock` of a trial gives the same actions and tables. Saves run on the monotonic clock.
//!
//! Subscribes `person` (miro_rl_msgs/Person), `touch` (miro_rl_msgs/TouchEvent),
//! `energy/decision` (EnergyDecision: go_to_dock pauses engagement, play resumes it).
//! Publishes `engagement/action` (EngagementAction), `engagement/status` (EngagementStatus, latched).
//! Services `~save`, `~reset` (std_srvs/Trigger), `~freeze` (std_srvs/SetBool).
//!
//! Input ages (`miro_rl_core::freshness`, on ROS time at arrival): `person` goes stale after the
//! learner's `person_timeout` (no one in view: reported at info level, it is no fault),
//! `motion_state` (subscribed for its age only) after `~motion_state_stale_after` s (default 2; a
//! warning: the bridge is gone); the energy decision is latched and sent on change, so it only
//! has an age. EngagementStatus carries the three ages and the `stale` list.

use std::path::{Path, PathBuf};

use miro_e::touch::TouchEvent;
use miro_rl_core::energy::EnergyAction;
use miro_rl_core::engagement::{validate_person_id, EngagementLearner, Event, Input, MotionState, GUEST};
use miro_rl_core::error::Chain;
use miro_rl_core::freshness::{Change, Freshness};
use miro_rl_core::reorder::{Next, Reorder};
use miro_rl_core::time::{Clocked, RosTime};
use miro_rl_core::vocab::{Feed, Mode, Vocab};
use miro_rl_nodes::common::{self, set_bool, trigger, Clock, Periodic, Refusals, Shared, StartError, Topic};
use miro_rl_nodes::iface::{engagement_learner::Params, topics};
use miro_rl_nodes::learner_msgs;
use miro_rl_nodes::msgs::{miro_rl_msgs, std_srvs};
use miro_rl_store::persons::{load_person_tables, save_person_tables};
use miro_rl_store::StoreError;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use rosrust::{ros_info, ros_warn, ros_warn_throttle};

struct Node {
    learner: EngagementLearner,
    rng: Xoshiro256PlusPlus,
    /// Inputs waiting for ROS time to pass their stamp by the reorder window.
    inbox: Reorder<Input>,
    late_warned: u64,
    dir: PathBuf,
    seq: u64,
    refused: Refusals,
    out: Vec<Event>,
    action_pub: Topic<miro_rl_msgs::EngagementAction>,
    status_pub: Topic<miro_rl_msgs::EngagementStatus>,
    /// The ages of the person stream, the energy decision and the motion state (ROS time).
    fresh: Freshness<Feed>,
    changes: Vec<Change<Feed>>,
}

impl Node {
    /// Hands `input` to the learner at its stamp `t` and publishes what it answers, stamped
    /// with the learner's time (which never goes back).
    fn handle_at(&mut self, input: Input, t: RosTime) {
        if matches!(input, Input::Pause | Input::Resume) && (input == Input::Pause) != self.learner.is_paused() {
            let (says, now) = if input == Input::Pause {
                (EnergyAction::GoToDock, "paused")
            } else {
                (EnergyAction::Play, "resumed")
            };
            ros_info!("energy level says {says}: engagement {now}");
        }
        let mut out = std::mem::take(&mut self.out);
        out.clear();
        self.learner.handle(input, t, &mut self.rng, &mut out);
        let now = self.learner.clock().unwrap_or(t);
        for e in &out {
            learner_msgs::log_event(e);
            if let Some(m) = learner_msgs::engagement_action(e, self.seq + 1, now) {
                self.seq += 1;
                self.action_pub.send(m);
            }
        }
        if !out.is_empty() {
            self.publish_status();
        }
        self.out = out;
    }

    /// Takes every input and deadline up to `watermark` (`None`: everything left, shutting
    /// down), in stamp order (`miro_rl_core::reorder`).
    fn advance(&mut self, watermark: Option<RosTime>) {
        loop {
            let deadline = self.learner.deadline();
            let next = match watermark {
                Some(w) => self.inbox.next(w, deadline),
                None => self.inbox.next_flush(deadline),
            };
            match next {
                None => break,
                Some(Next::Tick { at }) => self.handle_at(Input::Tick, at),
                Some(Next::Input { at, input, .. }) => self.handle_at(input, at),
            }
        }
        if self.inbox.late() > self.late_warned {
            self.late_warned = self.inbox.late();
            ros_warn_throttle!(
                10.0,
                "{} inputs so far arrived more than ~reorder_window ({} s) after their stamp: taken at once",
                self.late_warned,
                self.inbox.window()
            );
        }
    }

    fn queue(&mut self, t: RosTime, rank: u8, input: Input) {
        self.inbox.push(t, rank, input);
    }

    fn on_person(&mut self, m: miro_rl_msgs::Person) {
        // `_guest` is the recogniser's word for a face that matches no one enrolled.
        let valid = if m.id == GUEST { Ok(()) } else { validate_person_id(&m.id) };
        if let Err(e) = valid {
            self.refused.refuse(format_args!("person message: {e}"));
        } else if !(m.confidence.is_finite() && (0.0..=1.0).contains(&m.confidence)) {
            self.refused.refuse(format_args!("person {}: confidence {} is outside [0, 1]", m.id, m.confidence));
        } else {
            self.seen(Feed::Person);
            let t = common::input_stamp(m.header.stamp, "person message");
            self.queue(t, RANK_PERSON, Input::PersonSeen(m.id));
        }
    }

    fn on_touch(&mut self, m: &miro_rl_msgs::TouchEvent) {
        let kind = &m.kind;
        match TouchEvent::parse_text(kind) {
            Ok(e) => self.queue(common::input_stamp(m.header.stamp, "touch event"), RANK_TOUCH, e.into()),
            Err(e) => self.refused.refuse(format_args!("touch event: {e}")),
        }
    }

    fn on_energy(&mut self, m: &miro_rl_msgs::EnergyDecision) {
        let action = &m.action;
        // Only a known action pauses or resumes: anything else is refused, counted and warned about.
        let input = match EnergyAction::parse_text(action) {
            Ok(a) => Input::from(a),
            Err(e) => return self.refused.refuse(format_args!("energy decision: {e}")),
        };
        self.seen(Feed::EnergyDecision);
        self.queue(common::input_stamp(m.header.stamp, "energy decision"), RANK_ENERGY, input);
    }

    /// The bridge's motion state: only its age matters here (the learner's state is its own).
    fn on_motion(&mut self, m: &miro_rl_msgs::MotionState) {
        let valid = MotionState::parse_text(&m.engagement_state).and(Mode::parse_text(&m.energy_mode).map(|_| ()));
        match valid {
            Ok(_) => self.seen(Feed::MotionState),
            Err(e) => self.refused.refuse(format_args!("motion state: {e}")),
        }
    }

    /// A valid message of `feed` arrived now.
    fn seen(&mut self, feed: Feed) {
        self.fresh.seen(feed, common::ros_time(), &mut self.changes);
        self.on_changes();
    }

    /// Inputs that went stale by `now`.
    fn check_inputs(&mut self, now: RosTime) {
        self.fresh.update(now, &mut self.changes);
        self.on_changes();
    }

    fn on_changes(&mut self) {
        self.changes.iter().for_each(learner_msgs::log_engagement_change);
        if !self.changes.is_empty() {
            self.publish_status();
        }
        self.changes.clear();
    }

    fn save(&self) -> Result<String, StoreError> {
        let n = save_person_tables(&self.learner, &self.dir)?;
        Ok(format!("saved {n} tables in {}", self.dir.display()))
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
        let now = common::ros_time();
        self.status_pub.send(learner_msgs::engagement_status(&self.learner, self.refused.count(), &self.fresh, now));
    }
}

/// Every person's table in `dir` into the learner (`miro_rl_store::persons`). A table that
/// does not load stops the node (and is left as it is).
fn load_models(learner: &mut EngagementLearner, dir: &Path) -> Result<(), StartError> {
    let loaded = load_person_tables(learner, dir).map_err(|e| format!("{}; move or repair it", Chain(&e)))?;
    for name in loaded.skipped {
        ros_warn!("skipping {name}: not a valid person id");
    }
    for id in loaded.persons {
        let m = learner.model(&id).expect("a loaded table is held");
        ros_info!("loaded the table of {id} ({} episodes, temperature {:.3})", m.episodes, m.temperature);
    }
    Ok(())
}

fn start() -> Result<(), StartError> {
    common::moved("~person_timeout", "~engagement/person_timeout")?;
    let p: Params = common::node_params()?;
    let robot = common::robot_name()?;
    let dir = common::data_dir()?;
    let (seed, window, save_period, status_rate, thresholds) =
        (p.seed(), p.reorder_window, p.save_period, p.status_rate, p.thresholds());
    let mut learner = EngagementLearner::new(p.engagement);
    load_models(&mut learner, &dir)?;
    let clock = Clock::start();
    let node = Shared::new(Node {
        learner,
        rng: Xoshiro256PlusPlus::seed_from_u64(seed),
        inbox: Reorder::new(window),
        late_warned: 0,
        dir,
        seq: 0,
        refused: Refusals::default(),
        out: Vec::new(),
        action_pub: Topic::declared(&topics::ENGAGEMENT_ACTION, &robot, 10)?,
        status_pub: Topic::declared(&topics::ENGAGEMENT_STATUS, &robot, 10)?,
        fresh: Freshness::new(common::ros_time(), &thresholds)?,
        changes: Vec::new(),
    });
    {
        let n = node.lock();
        n.save()?;
        n.publish_status();
    }
    // Every callback wakes the main loop: the learner's deadline may have moved.
    let (n, w) = (node.clone(), node.clone());
    let _person = common::subscribe(&topics::PERSON, &robot, 10, move |m| {
        n.lock().on_person(m);
        w.wake();
    })?;
    let (n, w) = (node.clone(), node.clone());
    let _touch = common::subscribe(&topics::TOUCH, &robot, 50, move |m| {
        n.lock().on_touch(&m);
        w.wake();
    })?;
    let (n, w) = (node.clone(), node.clone());
    let _energy = common::subscribe(&topics::ENERGY_DECISION, &robot, 10, move |m| {
        n.lock().on_energy(&m);
        w.wake();
    })?;
    let (n, w) = (node.clone(), node.clone());
    let _motion = common::subscribe(&topics::MOTION_STATE, &robot, 10, move |m| {
        n.lock().on_motion(&m);
        w.wake();
    })?;
    let n = node.clone();
    let _save =
        rosrust::service::<std_srvs::Trigger, _>(&topics::SAVE.resolve(""), move |_| Ok(trigger(n.lock().save())))?;
    let (n, w) = (node.clone(), node.clone());
    let _reset = rosrust::service::<std_srvs::Trigger, _>(&topics::RESET.resolve(""), move |_| {
        let r = trigger(n.lock().reset());
        w.wake();
        Ok(r)
    })?;
    let (n, w) = (node.clone(), node.clone());
    let _freeze = rosrust::service::<std_srvs::SetBool, _>(&topics::FREEZE.resolve(""), move |req| {
        let r = set_bool(n.lock().freeze(req.data));
        w.wake();
        Ok(r)
    })?;

    node.wake_on_shutdown();
    let mut saves = Periodic::new(save_period, clock.wall());
    let mut status = Periodic::new(1.0 / status_rate, common::ros_time());
    let mut n = node.lock();
    while rosrust::is_ok() {
        let now = common::ros_time();
        n.advance(Some(now - window));
        n.check_inputs(now);
        if status.due(now) {
            n.publish_status();
        }
        if saves.due(clock.wall()) {
            if let Err(e) = n.save() {
                ros_warn!("periodic save failed: {}", Chain(&e));
            }
        }
        // Sleep until the first of (ROS time): the learner's deadline (just past it) or the next
        // input due, each plus the window, the next status; or the next save (monotonic); a
        // callback or shutdown wakes it sooner.
        let due = [n.inbox.next_due(n.learner.deadline()), status.next(), n.fresh.deadline()]
            .into_iter()
            .flatten()
            .min_by(|a, b| a.total_cmp(b));
        n = node.wait_for(n, due, saves.next(), &clock);
    }
    n.advance(None);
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

/// Tie-break between inputs stamped alike: the energy level first, then persons, then touch.
const RANK_ENERGY: u8 = 0;
const RANK_PERSON: u8 = 1;
const RANK_TOUCH: u8 = 2;

fn main() {
    common::run("engagement_learner", start);
}
