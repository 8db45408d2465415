//! battery_learner: the energy level on the robot. Loads its table (or trains one in
//! simulation when there is none), follows the battery voltage and the motion state, publishes
//! the play / go-to-dock decision whenever it changes, with its reason, and its status.
//! Everything it decides is `miro_rl_core::energy::OnlineEnergy`'s; this file is wiring. Its
//! params and topics: `miro_rl_nodes::iface::battery_learner`. Services `~save`, `~reset`
//! (std_srvs/Trigger), `~freeze` (std_srvs/SetBool).
//!
//! Time: ROS time (`/use_sim_time` honoured). Both inputs are stamped (BatteryVoltage and
//! MotionState headers); they are taken in stamp order across the two topics once ROS time has
//! passed the stamp by `~reorder_window` (`miro_rl_core::reorder`), and the inputs' ages
//! (`miro_rl_core::freshness`) run on the same stamps, their deadlines merged in as ticks. So
//! the decisions depend only on the stamped inputs, and a `rosbag play --clock` of a trial gives
//! the same decisions and table. A decision is stamped with the time it was decided: its input's
//! stamp plus the window (so it reaches the engagement learner inside that one's own window).
//!
//! Stale inputs: no valid battery reading for `~battery_stale_after` s makes the battery data
//! stale: a warning, the decision in force published again with `stale` true, nothing decided
//! or learned until a valid reading comes (`OnlineEnergy::set_stale`), then the decision again
//! with `stale` false. No motion state for `~motion_state_stale_after` s is warned about.

use std::path::{Path, PathBuf};

use miro_e::limits::check_voltage;
use miro_rl_core::energy::online::Rule;
use miro_rl_core::energy::{self, Decision, EnergyConfig, Mode, OnlineEnergy, Step, Trained};
use miro_rl_core::freshness::{Change, Freshness};
use miro_rl_core::reorder::{Next, Reorder};
use miro_rl_core::table_file::TableKind;
use miro_rl_core::time::{Clocked, RosTime};
use miro_rl_core::vocab::{Feed, Vocab};
use miro_rl_core::QTable;
use miro_rl_nodes::common::{self, set_bool, trigger, Clock, Periodic, Refusals, Shared, StartError, Topic};
use miro_rl_nodes::iface::{battery_learner::Params, topics};
use miro_rl_nodes::learner_msgs::{self, age_text};
use miro_rl_nodes::msgs::{miro_rl_msgs, std_srvs};
use miro_rl_store::StoreError;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use rosrust::{ros_info, ros_warn};

enum In {
    Volts(f64),
    Mode(Mode),
}
/// Tie-break between inputs stamped alike: the motion state first.
const RANK_MODE: u8 = 0;
const RANK_VOLTS: u8 = 1;

struct Node {
    online: OnlineEnergy,
    inbox: Reorder<In>,
    /// Whether ROS time has started (under sim time it is 0 until the first `/clock`).
    started: bool,
    refused: Refusals,
    path: PathBuf,
    seed: u64,
    rng: Xoshiro256PlusPlus,
    /// `online.updates()` at the last save: more since means unsaved learning.
    saved_updates: Option<u64>,
    decision_pub: Topic<miro_rl_msgs::EnergyDecision>,
    status_pub: Topic<miro_rl_msgs::EnergyStatus>,
    /// The ages of the battery stream and the motion state, on their stamps.
    fresh: Freshness<Feed>,
    /// The reason of the decision in force, as last published.
    reason: String,
}

fn train(cfg: &EnergyConfig, seed: u64) -> Trained {
    energy::train(cfg, &mut Xoshiro256PlusPlus::seed_from_u64(seed))
}

impl Node {
    fn save(&mut self) -> Result<String, StoreError> {
        miro_rl_store::save_table(&self.path, &self.online.table_file(self.seed))?;
        self.saved_updates = Some(self.online.updates());
        Ok(format!("saved {}", self.path.display()))
    }

    fn on_voltage(&mut self, m: &miro_rl_msgs::BatteryVoltage) {
        match check_voltage(f64::from(m.voltage)) {
            Ok(v) => self.inbox.push(common::input_stamp(m.header.stamp, "battery voltage"), RANK_VOLTS, In::Volts(v)),
            Err(e) => self.refused.refuse(format_args!("battery reading: {e}")),
        }
    }

    fn on_mode(&mut self, m: &miro_rl_msgs::MotionState) {
        match Mode::parse_text(&m.energy_mode) {
            Ok(mode) => self.inbox.push(common::input_stamp(m.header.stamp, "motion state"), RANK_MODE, In::Mode(mode)),
            Err(e) => self.refused.refuse(format_args!("motion state: {e}")),
        }
    }

    /// Takes every input and freshness deadline up to `watermark`, in stamp order. What they
    /// lead to is stamped with the time it is decided: the input's stamp (or the deadline) plus
    /// the reorder window, so that it reaches the engagement learner within its own window.
    fn advance(&mut self, watermark: Option<RosTime>) {
        loop {
            let next = match watermark {
                Some(w) => self.inbox.next(w, self.fresh.deadline()),
                None => self.inbox.next_flush(self.fresh.deadline()),
            };
            let mut changes = vec![];
            match next {
                None => break,
                Some(Next::Tick { at }) => {
                    self.fresh.update(at, &mut changes);
                    self.on_changes(changes, at + self.inbox.window());
                }
                Some(Next::Input { at, input, .. }) => {
                    let feed = if matches!(input, In::Volts(_)) { Feed::Battery } else { Feed::MotionState };
                    self.fresh.seen(feed, at, &mut changes);
                    let decided = at + self.inbox.window();
                    self.on_changes(changes, decided);
                    let step = match input {
                        In::Volts(v) => self.online.reading_at(v, at, &mut self.rng),
                        In::Mode(m) => self.online.set_mode(m, &mut self.rng),
                    };
                    self.publish(step, decided);
                }
            }
        }
    }

    fn on_changes(&mut self, changes: Vec<Change<Feed>>, t: RosTime) {
        for c in changes {
            match c {
                Change::WentStale { input: Feed::Battery, age } => {
                    let kept = self.online.decision().map_or("no decision yet".to_string(), |d| {
                        format!("keeping the last decision ({}), learning nothing", d.action)
                    });
                    ros_warn!(
                        "no valid battery reading {}: battery data stale; {kept} until it is back",
                        age_text(age)
                    );
                    let _ = self.online.set_stale(true, &mut self.rng);
                    self.resend_decision(t);
                }
                Change::Recovered { input: Feed::Battery, gap } => {
                    ros_info!("battery readings back after {gap:.1} s: deciding from fresh data again");
                    match self.online.set_stale(false, &mut self.rng) {
                        // The mode changed while stale: decide afresh (sent even when the action stays).
                        Some(step) => {
                            self.reason = step.reason.clone();
                            self.send_decision(&step.decision, step.reason, t);
                        }
                        None => self.resend_decision(t),
                    }
                }
                Change::WentStale { input, age } => {
                    let mode = self.online.status().mode;
                    ros_warn!("no valid {} {}: the energy mode stays {mode}", input.label(), age_text(age));
                }
                Change::Recovered { input, gap } => {
                    ros_info!("{} back after {gap:.1} s", input.label());
                }
            }
        }
    }

    /// The decision in force again (after a change of staleness), if there is one.
    fn resend_decision(&self, t: RosTime) {
        if let Some(d) = self.online.decision().copied() {
            let reason = match self.fresh.age(Feed::Battery, t) {
                _ if !self.online.is_stale() => self.reason.clone(),
                Some(a) => format!("battery data stale for {a:.1} s: keeping the last decision; {}", self.reason),
                None => format!("battery data stale: no valid reading yet; {}", self.reason),
            };
            self.send_decision(&d, reason, t);
        }
    }

    fn send_decision(&self, d: &Decision, reason: String, t: RosTime) {
        let age = self.fresh.age_or_inf(Feed::Battery, common::ros_time());
        self.decision_pub.send(learner_msgs::energy_decision(d, reason, self.online.is_stale(), age, t));
    }

    /// Publishes a step's decision when it changed, stamped `t` (the input's time).
    fn publish(&mut self, step: Option<Step>, t: RosTime) {
        let Some(Step { decision: d, changed, reason }) = step else { return };
        if changed {
            // The safety rule (level 0: always go and charge) is outside the learning: a warning.
            match d.rule {
                Some(Rule::Safety) => {
                    ros_warn!("decision: {} ({reason})", d.action);
                }
                _ => {
                    ros_info!("decision: {} ({reason})", d.action);
                }
            }
            self.reason = reason.clone();
            self.send_decision(&d, reason, t);
        }
        self.publish_status();
    }

    fn publish_status(&self) {
        let now = common::ros_time();
        self.status_pub.send(learner_msgs::energy_status(&self.online, self.refused.count(), &self.fresh, now));
    }

    fn reset(&mut self) -> Result<String, StoreError> {
        let t = train(self.online.config(), self.seed);
        self.online.replace_table(t.table, t.episodes.len() as u64);
        ros_info!("reset: the table was re-trained in simulation (seed {})", self.seed);
        let saved = self.save().map(|m| format!("re-trained in simulation; {m}"));
        self.publish_status();
        saved
    }

    fn freeze(&mut self, frozen: bool) -> String {
        self.online.set_frozen(frozen);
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
        online,
        inbox: Reorder::new(p.reorder_window),
        started: now.secs() > 0.0,
        refused: Refusals::default(),
        path,
        seed,
        rng: Xoshiro256PlusPlus::seed_from_u64(seed.wrapping_add(1)),
        saved_updates: None,
        decision_pub: Topic::declared(&topics::ENERGY_DECISION, &robot, 10)?,
        status_pub: Topic::declared(&topics::ENERGY_STATUS, &robot, 10)?,
        fresh: Freshness::new(now, &p.thresholds())?,
        reason: String::new(),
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
    let (n, w) = (node.clone(), node.clone());
    let _battery = common::subscribe(&topics::BATTERY_VOLTAGE, &robot, 10, move |m| {
        n.lock().on_voltage(&m);
        w.wake();
    })?;
    let (n, w) = (node.clone(), node.clone());
    let _motion = common::subscribe(&topics::MOTION_STATE, &robot, 10, move |m| {
        n.lock().on_mode(&m);
        w.wake();
    })?;
    let n = node.clone();
    let _save =
        rosrust::service::<std_srvs::Trigger, _>(&topics::SAVE.resolve(""), move |_| Ok(trigger(n.lock().save())))?;
    let n = node.clone();
    let _reset =
        rosrust::service::<std_srvs::Trigger, _>(&topics::RESET.resolve(""), move |_| Ok(trigger(n.lock().reset())))?;
    let n = node.clone();
    let _freeze = rosrust::service::<std_srvs::SetBool, _>(&topics::FREEZE.resolve(""), move |r| {
        Ok(set_bool(n.lock().freeze(r.data)))
    })?;

    // Inputs and status in ROS time, saves on the monotonic clock; `wait_for` follows sim time
    // and shutdown or a callback wakes it.
    node.wake_on_shutdown();
    let mut status = Periodic::new(1.0 / p.status_rate, now);
    let mut n = node.lock();
    while rosrust::is_ok() {
        let now = common::ros_time();
        if !n.started && now.secs() > 0.0 {
            n.started = true;
            n.fresh.restart(now); // sim time: the clock started only now
        }
        if n.started {
            n.advance(Some(now - p.reorder_window));
        }
        if status.due(now) {
            n.publish_status();
        }
        if saves.due(clock.wall()) && n.saved_updates != Some(n.online.updates()) {
            if let Err(e) = n.save() {
                ros_warn!("periodic save failed: {}", miro_rl_core::error::Chain(&e));
            }
        }
        let due =
            [n.inbox.next_due(n.fresh.deadline()), status.next()].into_iter().flatten().min_by(|a, b| a.total_cmp(b));
        n = node.wait_for(n, due, saves.next(), &clock);
    }
    n.advance(None);
    let saved = n.save();
    drop(n);
    match saved {
        Ok(m) => {
            ros_info!("shutting down: {m}");
        }
        Err(e) => {
            ros_warn!("shutting down: save failed: {}", miro_rl_core::error::Chain(&e));
        }
    }
    Ok(())
}

fn main() {
    common::run("battery_learner", start);
}
