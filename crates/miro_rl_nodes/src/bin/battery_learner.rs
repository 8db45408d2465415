//! battery_learner: the energy level on the robot. Loads its table (or trains one in
//! simulation when there is none), follows the battery voltage and the motion state, publishes
//! the play / go-to-dock decision whenever it changes, with its reason, and its status. What it
//! decides, and when (stamp order, staleness, decision stamps), is
//! `miro_rl_core::energy::node::EnergyNode`'s; this file is wiring. Params and topics:
//! `miro_rl_nodes::iface::battery_learner`. Time: ROS time (`/use_sim_time` honoured).

use std::path::{Path, PathBuf};

use miro_e::limits::check_voltage;
use miro_rl_core::energy::node::{EnergyEvent, EnergyInput, EnergyNode};
use miro_rl_core::energy::{self, EnergyConfig, Mode, OnlineEnergy, Trained};
use miro_rl_core::table_file::TableKind;
use miro_rl_core::time::{Clocked, RosTime};
use miro_rl_core::vocab::{Feed, Vocab};
use miro_rl_core::QTable;
use miro_rl_nodes::common::{self, set_bool, trigger, Clock, Periodic, Refusals, Shared, StartError, Topic};
use miro_rl_nodes::iface::{battery_learner::Params, topics};
use miro_rl_nodes::learner_msgs;
use miro_rl_nodes::msgs::miro_rl_msgs;
use miro_rl_store::StoreError;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use rosrust::{ros_info, ros_warn};

struct Node {
    core: EnergyNode,
    refused: Refusals,
    path: PathBuf,
    seed: u64,
    rng: Xoshiro256PlusPlus,
    /// `online.updates()` at the last save: more since means unsaved learning.
    saved_updates: Option<u64>,
    decision_pub: Topic<miro_rl_msgs::EnergyDecision>,
    status_pub: Topic<miro_rl_msgs::EnergyStatus>,
}

fn train(cfg: &EnergyConfig, seed: u64) -> Trained {
    energy::train(cfg, &mut Xoshiro256PlusPlus::seed_from_u64(seed))
}

impl Node {
    fn save(&mut self) -> Result<String, StoreError> {
        miro_rl_store::save_table(&self.path, &self.core.online().table_file(self.seed))?;
        self.saved_updates = Some(self.core.online().updates());
        Ok(format!("saved {}", self.path.display()))
    }

    fn on_voltage(&mut self, m: &miro_rl_msgs::BatteryVoltage) {
        match check_voltage(f64::from(m.voltage)) {
            Ok(v) => self.core.push(common::input_stamp(m.header.stamp, "battery voltage"), EnergyInput::Volts(v)),
            Err(e) => self.refused.refuse(format_args!("battery reading: {e}")),
        }
    }

    fn on_mode(&mut self, m: &miro_rl_msgs::MotionState) {
        match Mode::parse_text(&m.energy_mode) {
            Ok(mode) => self.core.push(common::input_stamp(m.header.stamp, "motion state"), EnergyInput::Mode(mode)),
            Err(e) => self.refused.refuse(format_args!("motion state: {e}")),
        }
    }

    /// Takes what is due at `now` (`None`: everything still waiting, at shutdown) and carries
    /// out what the core decided.
    fn advance(&mut self, now: Option<RosTime>) {
        let mut events = vec![];
        match now {
            Some(now) => self.core.advance(now, &mut self.rng, &mut events),
            None => self.core.flush(&mut self.rng, &mut events),
        }
        for e in events {
            match e {
                EnergyEvent::Decision { decision, reason, stale, at } => {
                    let age = self.core.fresh().age_or_inf(Feed::Battery, common::ros_time());
                    self.decision_pub.send(learner_msgs::energy_decision(&decision, reason, stale, age, at));
                }
                EnergyEvent::Log { warn: true, text } => {
                    ros_warn!("{text}");
                }
                EnergyEvent::Log { warn: false, text } => {
                    ros_info!("{text}");
                }
                EnergyEvent::Status => self.publish_status(),
            }
        }
    }

    fn publish_status(&self) {
        let now = common::ros_time();
        self.status_pub.send(learner_msgs::energy_status(
            self.core.online(),
            self.refused.count(),
            self.core.fresh(),
            now,
        ));
    }

    fn reset(&mut self) -> Result<String, StoreError> {
        let t = train(self.core.online().config(), self.seed);
        self.core.online_mut().replace_table(t.table, t.episodes.len() as u64);
        ros_info!("reset: the table was re-trained in simulation (seed {})", self.seed);
        let saved = self.save().map(|m| format!("re-trained in simulation; {m}"));
        self.publish_status();
        saved
    }

    fn freeze(&mut self, frozen: bool) -> String {
        self.core.online_mut().set_frozen(frozen);
        ros_info!("learning {}", if frozen { "frozen: exploit only" } else { "unfrozen" });
        self.publish_status();
        format!("frozen = {frozen}")
    }
}

fn load_or_train(path: &Path, cfg: &EnergyConfig, seed: u64) -> Result<(QTable, u64), StartError> {
    let labels = (energy::state_labels(), energy::action_labels());
    match miro_rl_store::load_table_if_present(path, TableKind::Energy, &labels.0, &labels.1) {
        Ok(Some((file, table))) => {
            ros_info!("loaded the energy table {} ({} episodes)", path.display(), file.episodes);
            Ok((table, file.episodes))
        }
        Ok(None) => {
            let t = train(cfg, seed);
            ros_info!("no table at {}: trained one in simulation (seed {seed})", path.display());
            Ok((t.table, t.episodes.len() as u64))
        }
        Err(e) => Err(format!("{}; move or repair it, or set ~table_file", miro_rl_core::error::Chain(&e)).into()),
    }
}

fn start() -> Result<(), StartError> {
    let p: Params = common::node_params()?;
    let robot = common::robot_name()?;
    let dir = common::data_dir()?;
    let path = if p.table_file.is_empty() { dir.join("energy.yaml") } else { PathBuf::from(&p.table_file) };
    let seed = p.seed();
    let (table, episodes) = load_or_train(&path, &p.energy, seed)?;
    let online = OnlineEnergy::new(table, p.energy.clone(), p.online(), episodes);
    match online.threshold() {
        Some(t) => {
            let below = t.voltage.map(|v| format!(", i.e. below {v:.2} V")).unwrap_or_default();
            ros_info!("learned threshold: dock preferred at level {} and below{below}", t.level);
        }
        None => {
            ros_warn!("this table never prefers the dock while playing");
        }
    }
    let now = common::ros_time();
    let node = Shared::new(Node {
        core: EnergyNode::new(online, p.reorder_window, &p.thresholds(), now)?,
        refused: Refusals::default(),
        path,
        seed,
        rng: Xoshiro256PlusPlus::seed_from_u64(seed.wrapping_add(1)),
        saved_updates: None,
        decision_pub: Topic::declared(&topics::ENERGY_DECISION, &robot, 10)?,
        status_pub: Topic::declared(&topics::ENERGY_STATUS, &robot, 10)?,
    });
    {
        let mut n = node.lock();
        n.save()?;
        n.publish_status();
    }
    // The save timer starts before learning does (with the subscriptions), so that a kill -9
    // loses at most one save period of learning, the first period included.
    let clock = Clock::start();
    let mut saves = Periodic::new(p.save_period, clock.wall());
    let _battery = node.subscribe(&topics::BATTERY_VOLTAGE, &robot, 10, |n, m| n.on_voltage(&m))?;
    let _motion = node.subscribe(&topics::MOTION_STATE, &robot, 10, |n, m| n.on_mode(&m))?;
    let _save = node.serve(&topics::SAVE, |n, _| trigger(n.save()))?;
    let _reset = node.serve(&topics::RESET, |n, _| trigger(n.reset()))?;
    let _freeze = node.serve(&topics::FREEZE, |n, r| set_bool(n.freeze(r.data)))?;

    // Inputs and status in ROS time, saves on the monotonic clock; `wait_for` follows sim time
    // and shutdown or a callback wakes it.
    node.wake_on_shutdown();
    let mut status = Periodic::new(1.0 / p.status_rate, now);
    let mut n = node.lock();
    while rosrust::is_ok() {
        let now = common::ros_time();
        n.advance(Some(now));
        if status.due(now) {
            n.publish_status();
        }
        if saves.due(clock.wall()) && n.saved_updates != Some(n.core.online().updates()) {
            if let Err(e) = n.save() {
                ros_warn!("periodic save failed: {}", miro_rl_core::error::Chain(&e));
            }
        }
        let due = [n.core.deadline(), status.next()].into_iter().flatten().min_by(|a, b| a.total_cmp(b));
        n = node.wait_for(n, due, saves.next(), &clock);
    }
    n.advance(None);
    common::log_save("shutting down", n.save());
    Ok(())
}

fn main() {
    common::run("battery_learner", start);
}
