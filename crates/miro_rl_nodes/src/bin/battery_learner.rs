//! battery_learner: the energy level on the robot. Loads its table (or trains one in
//! simulation when there is none), follows the battery voltage and the motion state, publishes
//! the play / go-to-dock decision whenever it changes, with its reason, and its status.
//! Everything it decides is `miro_rl_core::energy::OnlineEnergy`'s; this file is wiring.
//!
//! Subscribes `battery_voltage` (std_msgs/Float32), `motion_state` (miro_rl_msgs/MotionState).
//! Publishes `energy/decision` (EnergyDecision, latched), `energy/status` (EnergyStatus, latched).
//! Services `~save`, `~reset` (std_srvs/Trigger), `~freeze` (std_srvs/SetBool).
//!
//! Stale inputs (`miro_rl_core::freshness`, on ROS time): no valid battery reading for
//! `~battery_stale_after` s (default 5) makes the battery data stale: a warning to /rosout, the
//! decision in force published again with `stale` true and a reason saying so, nothing decided or
//! learned until a valid reading comes (`OnlineEnergy::set_stale`), then an info and the decision
//! again with `stale` false. No motion state for `~motion_state_stale_after` s (default 2) is
//! warned about (the energy mode stays the last one). EnergyStatus carries both ages and the
//! `stale` list.
//!
//! Time: ROS time (`/use_sim_time` honoured). Inputs are taken as they arrive; a decision is
//! stamped with the time of the input that led to it (a motion state's header stamp; a voltage's
//! arrival, since std_msgs/Float32 carries no stamp). The status goes out at `~status_rate` in
//! ROS time; saves run on the monotonic clock.

use std::path::PathBuf;

use miro_e::limits::check_voltage;
use miro_rl_core::energy::{self, Decision, EnergyConfig, Mode, OnlineConfig, OnlineEnergy, Step, Trained};
use miro_rl_core::freshness::{Change, Freshness, Thresholds};
use miro_rl_core::table_file::TableKind;
use miro_rl_core::vocab::{Feed, Vocab};
use miro_rl_nodes::common::{self, param, set_bool, trigger, Every, Refusals, Shared, StartError, Topic};
use miro_rl_nodes::msgs::{miro_rl_msgs, std_msgs, std_srvs};
use miro_rl_store::StoreError;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use rosrust::{ros_info, ros_warn};

struct Node {
    online: OnlineEnergy,
    refused: Refusals,
    path: PathBuf,
    seed: u64,
    rng: Xoshiro256PlusPlus,
    /// `online.updates()` at the last save: more since means unsaved learning.
    saved_updates: Option<u64>,
    decision_pub: Topic<miro_rl_msgs::EnergyDecision>,
    status_pub: Topic<miro_rl_msgs::EnergyStatus>,
    /// The ages of the battery stream and the motion state (ROS time).
    fresh: Freshness<Feed>,
    changes: Vec<Change<Feed>>,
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

    fn on_voltage(&mut self, raw: f32) {
        match check_voltage(f64::from(raw)) {
            Ok(v) => {
                let t = common::ros_now();
                self.seen(Feed::Battery, t);
                let step = self.online.reading(v, &mut self.rng);
                self.publish(step, t);
            }
            Err(e) => self.refused.refuse(format_args!("battery reading: {e}")),
        }
    }

    fn on_mode(&mut self, m: &miro_rl_msgs::MotionState) {
        let mode = &m.energy_mode;
        match Mode::parse_text(mode) {
            Ok(mode) => {
                self.seen(Feed::MotionState, common::ros_now());
                let t = common::input_time(m.header.stamp, "motion state");
                let step = self.online.set_mode(mode, &mut self.rng);
                self.publish(step, t);
            }
            Err(e) => self.refused.refuse(format_args!("motion state: {e}")),
        }
    }

    /// A valid message of `feed` arrived at `t` (ROS seconds).
    fn seen(&mut self, feed: Feed, t: f64) {
        self.fresh.seen(feed, t, &mut self.changes);
        self.on_changes(t);
    }

    /// Inputs that went stale by `t` (ROS seconds).
    fn check_inputs(&mut self, t: f64) {
        self.fresh.update(t, &mut self.changes);
        self.on_changes(t);
    }

    fn on_changes(&mut self, t: f64) {
        for c in std::mem::take(&mut self.changes) {
            match c {
                Change::WentStale { input: Feed::Battery, age } => {
                    let age = age.map_or("since the start".to_string(), |a| format!("for {a:.1} s"));
                    let kept = self.online.decision().map_or("no decision yet".to_string(), |d| {
                        format!("keeping the last decision ({}), learning nothing", d.action)
                    });
                    ros_warn!("no valid battery reading {age}: battery data stale; {kept} until it is back");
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
                    let age = age.map_or("since the start".to_string(), |a| format!("for {a:.1} s"));
                    ros_warn!("no valid {} {age}: the energy mode stays {}", input.label(), self.online.status().mode);
                }
                Change::Recovered { input, gap } => {
                    ros_info!("{} back after {gap:.1} s", input.label());
                }
            }
        }
    }

    /// The decision in force again (after a change of staleness), if there is one.
    fn resend_decision(&self, t: f64) {
        if let Some(d) = self.online.decision().copied() {
            let reason = match self.fresh.age(Feed::Battery, t) {
                _ if !self.online.is_stale() => self.reason.clone(),
                Some(a) => format!("battery data stale for {a:.1} s: keeping the last decision; {}", self.reason),
                None => format!("battery data stale: no valid reading yet; {}", self.reason),
            };
            self.send_decision(&d, reason, t);
        }
    }

    fn send_decision(&self, d: &Decision, reason: String, t: f64) {
        self.decision_pub.send(miro_rl_msgs::EnergyDecision {
            header: common::header_at(t, ""),
            action: d.action.label().into(),
            mode: d.mode.label().into(),
            level: d.level,
            voltage: d.voltage as f32,
            q_play: d.q_play,
            q_dock: d.q_dock,
            reason,
            stale: self.online.is_stale(),
            battery_age: self.fresh.age_or_inf(Feed::Battery, common::ros_now()) as f32,
        });
    }

    /// Publishes a step's decision when it changed, stamped `t` (the input's time).
    fn publish(&mut self, step: Option<Step>, t: f64) {
        let Some(Step { decision: d, changed, reason }) = step else { return };
        if changed {
            ros_info!("decision: {} ({reason})", d.action);
            self.reason = reason.clone();
            self.send_decision(&d, reason, t);
        }
        self.publish_status();
    }

    fn publish_status(&self) {
        let now = common::ros_now();
        let s = self.online.status();
        self.status_pub.send(miro_rl_msgs::EnergyStatus {
            header: common::header_now(""),
            mode: s.mode.label().into(),
            level: s.level.unwrap_or(0),
            voltage: s.voltage.unwrap_or(f64::NAN) as f32,
            action: s.action.map(|a| a.label().to_string()).unwrap_or_default(),
            q_play: s.q_play.to_vec(),
            q_dock: s.q_dock.to_vec(),
            threshold_level: s.threshold.map_or(-1, |t| t.level as i8),
            threshold_voltage: s.threshold.and_then(|t| t.voltage).map_or(f32::NAN, |v| v as f32),
            epsilon: s.epsilon,
            episodes: s.episodes,
            online_updates: s.updates,
            learning_online: s.learning,
            frozen: s.frozen,
            rejected_readings: self.refused.count(),
            battery_age: self.fresh.age_or_inf(Feed::Battery, now) as f32,
            motion_state_age: self.fresh.age_or_inf(Feed::MotionState, now) as f32,
            stale: self.fresh.stale_labels(),
        });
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

fn start() -> Result<(), StartError> {
    let cfg: EnergyConfig = common::config_section("~energy", "energy")?;
    let dir = common::data_dir()?;
    let path = PathBuf::from(param("~table_file", dir.join("energy.yaml").to_string_lossy().into_owned())?);
    let seed = common::seed()?;
    let d = OnlineConfig::default();
    let online = OnlineConfig {
        learn_online: param("~learn_online", d.learn_online)?,
        online_epsilon: param("~online_epsilon", d.online_epsilon)?,
        voltage_smoothing: param("~voltage_smoothing", d.voltage_smoothing)?,
        voltage_hysteresis: param("~voltage_hysteresis", d.voltage_hysteresis)?,
    };
    common::check_params(&online)?;
    let save_period: f64 = param("~save_period", 60.0)?;
    let status_rate: f64 = param("~status_rate", 1.0)?;
    let thresholds = Thresholds(vec![
        (Feed::Battery, Some(param("~battery_stale_after", 5.0)?)),
        (Feed::MotionState, Some(param("~motion_state_stale_after", 2.0)?)),
    ]);
    common::check_params(&thresholds)?;
    let labels = (energy::state_labels(), energy::action_labels());
    let (table, episodes) = match miro_rl_store::load_table_if_present(&path, TableKind::Energy, &labels.0, &labels.1) {
        Ok(Some((file, table))) => {
            ros_info!("loaded the energy table {} ({} episodes)", path.display(), file.episodes);
            (table, file.episodes)
        }
        Ok(None) => {
            let t = train(&cfg, seed);
            ros_info!("no table at {}: trained one in simulation (seed {seed})", path.display());
            (t.table, t.episodes.len() as u64)
        }
        Err(e) => {
            return Err(format!("{}; move or repair it, or set ~table_file", miro_rl_core::error::Chain(&e)).into())
        }
    };
    let online = OnlineEnergy::new(table, cfg, online, episodes);
    match online.threshold() {
        Some(t) => {
            let below = t.voltage.map(|v| format!(", i.e. below {v:.2} V")).unwrap_or_default();
            ros_info!("learned threshold: dock preferred at level {} and below{below}", t.level);
        }
        None => {
            ros_warn!("this table never prefers the dock while playing");
        }
    }
    let node = Shared::new(Node {
        online,
        refused: Refusals::default(),
        path,
        seed,
        rng: Xoshiro256PlusPlus::seed_from_u64(seed.wrapping_add(1)),
        saved_updates: None,
        decision_pub: Topic::latched("energy/decision")?,
        status_pub: Topic::latched("energy/status")?,
        fresh: Freshness::new(common::ros_now(), &thresholds)?,
        changes: Vec::new(),
        reason: String::new(),
    });
    {
        let mut n = node.lock();
        n.save()?;
        n.publish_status();
    }
    // The save timer starts before learning does (with the subscriptions), so that a kill -9
    // loses at most one save period of learning, the first period included.
    let clock = common::Clock::start();
    let mut saves = Every::new(save_period);
    let n = node.clone();
    let _battery = rosrust::subscribe("battery_voltage", 10, move |m: std_msgs::Float32| n.lock().on_voltage(m.data))?;
    let n = node.clone();
    let _motion = rosrust::subscribe("motion_state", 10, move |m: miro_rl_msgs::MotionState| n.lock().on_mode(&m))?;
    let n = node.clone();
    let _save = rosrust::service::<std_srvs::Trigger, _>("~save", move |_| Ok(trigger(n.lock().save())))?;
    let n = node.clone();
    let _reset = rosrust::service::<std_srvs::Trigger, _>("~reset", move |_| Ok(trigger(n.lock().reset())))?;
    let n = node.clone();
    let _freeze = rosrust::service::<std_srvs::SetBool, _>("~freeze", move |r| Ok(set_bool(n.lock().freeze(r.data))))?;

    // Status in ROS time, saves on the monotonic clock; `wait_until` follows sim time and
    // shutdown wakes it (rosrust's own `rate` would sleep on, unwakeable, while `/clock` stands
    // still).
    node.wake_on_shutdown();
    let mut status = Every::new(1.0 / status_rate.clamp(0.1, 50.0));
    let mut n = node.lock();
    while rosrust::is_ok() {
        n.check_inputs(common::ros_now());
        if status.due(common::ros_now()) {
            n.publish_status();
        }
        if saves.due(clock.now()) && n.saved_updates != Some(n.online.updates()) {
            if let Err(e) = n.save() {
                ros_warn!("periodic save failed: {}", miro_rl_core::error::Chain(&e));
            }
        }
        let due = status.next().into_iter().chain(n.fresh.deadline()).min_by(f64::total_cmp);
        n = node.wait_until(n, due, saves.next().map(|t| clock.instant(t)));
    }
    drop(n);
    match node.lock().save() {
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
