//! engagement_learner: the engagement level. Follows recognised persons, touch events and the
//! energy decision; chooses actions by softmax from the person's own table; learns from head
//! pats; keeps one table per person. What it decides, and when (stamp order across its topics,
//! the learner's deadlines as ticks), is `miro_rl_core::engagement::node::EngagementNode`'s (on
//! `EngagementLearner`); this file is wiring. Params and topics:
//! `miro_rl_nodes::iface::engagement_learner`. Time: ROS time (`/use_sim_time` honoured); saves on
//! the monotonic clock. Input ages (`miro_rl_core::freshness`, on ROS time at arrival): `person`
//! goes stale after the learner's `person_timeout` (reported at info level: no one in view is
//! no fault), `motion_state` (subscribed for its age only) after `~motion_state_stale_after`.

use std::path::{Path, PathBuf};

use miro_e::touch::TouchEvent;
use miro_rl_core::energy::EnergyAction;
use miro_rl_core::engagement::node::{person_input, EngagementNode, NodeEvent};
use miro_rl_core::engagement::{EngagementLearner, Input, MotionState};
use miro_rl_core::error::Chain;
use miro_rl_core::freshness::Freshness;
use miro_rl_core::time::{Clocked, RosTime};
use miro_rl_core::vocab::{Feed, Mode, Vocab};
use miro_rl_nodes::common::{self, set_bool, trigger, Clock, Periodic, Refusals, Shared, StartError, Topic};
use miro_rl_nodes::iface::{engagement_learner::Params, topics};
use miro_rl_nodes::learner_msgs;
use miro_rl_nodes::msgs::miro_rl_msgs;
use miro_rl_store::persons::{load_person_tables, save_person_tables};
use miro_rl_store::StoreError;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use rosrust::{ros_info, ros_warn, ros_warn_throttle};

struct Node {
    core: EngagementNode,
    rng: Xoshiro256PlusPlus,
    dir: PathBuf,
    seq: u64,
    refused: Refusals,
    action_pub: Topic<miro_rl_msgs::EngagementAction>,
    status_pub: Topic<miro_rl_msgs::EngagementStatus>,
    /// The ages of the person stream, the energy decision and the motion state (ROS time).
    fresh: Freshness<Feed>,
}

impl Node {
    /// Takes what is due at `now` (`None`: everything still waiting, at shutdown) and
    /// publishes what the learner answers.
    fn advance(&mut self, now: Option<RosTime>) {
        let mut out = vec![];
        match now {
            Some(now) => self.core.advance(now, &mut self.rng, &mut out),
            None => self.core.flush(&mut self.rng, &mut out),
        }
        let mut learned = false;
        for e in out {
            match e {
                NodeEvent::Learner { event, at } => {
                    learned = true;
                    learner_msgs::log_event(&event);
                    if let Some(m) = learner_msgs::engagement_action(&event, self.seq + 1, at) {
                        self.seq += 1;
                        self.action_pub.send(m);
                    }
                }
                NodeEvent::Log { warn: true, text } => {
                    ros_warn_throttle!(10.0, "{text}");
                }
                NodeEvent::Log { warn: false, text } => {
                    ros_info!("{text}");
                }
            }
        }
        if learned {
            self.publish_status();
        }
    }

    fn on_person(&mut self, m: miro_rl_msgs::Person) {
        match person_input(&m.id, m.confidence) {
            Ok(input) => {
                self.fresh_at(Some(Feed::Person), common::ros_time());
                self.core.push(common::input_stamp(m.header.stamp, "person message"), input);
            }
            Err(e) => self.refused.refuse(e),
        }
    }

    fn on_touch(&mut self, m: &miro_rl_msgs::TouchEvent) {
        let kind = &m.kind;
        match TouchEvent::parse_text(kind) {
            Ok(e) => self.core.push(common::input_stamp(m.header.stamp, "touch event"), e.into()),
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
        self.fresh_at(Some(Feed::EnergyDecision), common::ros_time());
        self.core.push(common::input_stamp(m.header.stamp, "energy decision"), input);
    }

    /// The bridge's motion state: only its age matters here (the learner's state is its own).
    fn on_motion(&mut self, m: &miro_rl_msgs::MotionState) {
        let valid = MotionState::parse_text(&m.engagement_state).and(Mode::parse_text(&m.energy_mode).map(|_| ()));
        match valid {
            Ok(_) => self.fresh_at(Some(Feed::MotionState), common::ros_time()),
            Err(e) => self.refused.refuse(format_args!("motion state: {e}")),
        }
    }

    /// The inputs' freshness at `now`: a valid message of `feed` arrived (`None`: only what went
    /// stale by `now`); changes are logged and reported.
    fn fresh_at(&mut self, feed: Option<Feed>, now: RosTime) {
        let mut changes = vec![];
        match feed {
            Some(f) => self.fresh.seen(f, now, &mut changes),
            None => self.fresh.update(now, &mut changes),
        }
        changes.iter().for_each(learner_msgs::log_engagement_change);
        if !changes.is_empty() {
            self.publish_status();
        }
    }

    fn save(&self) -> Result<String, StoreError> {
        let n = save_person_tables(self.core.learner(), &self.dir)?;
        Ok(format!("saved {n} tables in {}", self.dir.display()))
    }

    fn reset(&mut self) -> Result<String, StoreError> {
        self.core.learner_mut().reset();
        ros_info!("reset: every table is fresh");
        let saved = self.save();
        self.publish_status();
        saved
    }

    fn freeze(&mut self, frozen: bool) -> String {
        self.core.learner_mut().set_frozen(frozen);
        ros_info!("learning {}", if frozen { "frozen: exploit only" } else { "unfrozen" });
        self.publish_status();
        format!("frozen = {frozen}")
    }

    fn publish_status(&self) {
        let now = common::ros_time();
        self.status_pub.send(learner_msgs::engagement_status(
            self.core.learner(),
            self.refused.count(),
            &self.fresh,
            now,
        ));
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
        core: EngagementNode::new(learner, window),
        rng: Xoshiro256PlusPlus::seed_from_u64(seed),
        dir,
        seq: 0,
        refused: Refusals::default(),
        action_pub: Topic::declared(&topics::ENGAGEMENT_ACTION, &robot, 10)?,
        status_pub: Topic::declared(&topics::ENGAGEMENT_STATUS, &robot, 10)?,
        fresh: Freshness::new(common::ros_time(), &thresholds)?,
    });
    {
        let n = node.lock();
        n.save()?;
        n.publish_status();
    }
    // Every callback wakes the main loop: the learner's deadline may have moved.
    let _person = node.subscribe(&topics::PERSON, &robot, 10, |n, m| n.on_person(m))?;
    let _touch = node.subscribe(&topics::TOUCH, &robot, 50, |n, m| n.on_touch(&m))?;
    let _energy = node.subscribe(&topics::ENERGY_DECISION, &robot, 10, |n, m| n.on_energy(&m))?;
    let _motion = node.subscribe(&topics::MOTION_STATE, &robot, 10, |n, m| n.on_motion(&m))?;
    let _save = node.serve(&topics::SAVE, |n, _| trigger(n.save()))?;
    let _reset = node.serve(&topics::RESET, |n, _| trigger(n.reset()))?;
    let _freeze = node.serve(&topics::FREEZE, |n, r| set_bool(n.freeze(r.data)))?;

    node.wake_on_shutdown();
    let mut saves = Periodic::new(save_period, clock.wall());
    let mut status = Periodic::new(1.0 / status_rate, common::ros_time());
    let mut n = node.lock();
    while rosrust::is_ok() {
        let now = common::ros_time();
        n.advance(Some(now));
        n.fresh_at(None, now);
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
        let due =
            [n.core.deadline(), status.next(), n.fresh.deadline()].into_iter().flatten().min_by(|a, b| a.total_cmp(b));
        n = node.wait_for(n, due, saves.next(), &clock);
    }
    n.advance(None);
    common::log_save("shutting down", n.save());
    Ok(())
}

fn main() {
    common::run("engagement_learner", start);
}
