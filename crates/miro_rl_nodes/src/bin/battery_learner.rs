//! battery_learner: the energy level on the robot. Loads its table (or trains one in
//! simulation when there is none), follows the battery voltage and the motion state, publishes
//! the play / go-to-dock decision whenever it changes, with its reason, and its status.
//!
//! Subscribes `battery_voltage` (std_msgs/Float32), `motion_state` (miro_rl_msgs/MotionState).
//! Publishes `energy/decision` (EnergyDecision, latched), `energy/status` (EnergyStatus, latched).
//! Services `~save`, `~reset` (std_srvs/Trigger), `~freeze` (std_srvs/SetBool).

use std::path::PathBuf;
use std::sync::{Arc, Mutex};

use miro_e::limits::check_voltage;
use miro_rl_core::energy::{self, Decision, EnergyAction, EnergyConfig, LevelTracker, Mode, OnlineEnergy};
use miro_rl_core::table_file::{TableFile, TableKind};
use miro_rl_nodes::common::{self, latched, param, trigger, SaveTimer, StartError};
use miro_rl_nodes::msgs::{miro_rl_msgs, std_msgs, std_srvs};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use rosrust::{ros_info, ros_warn, ros_warn_throttle};

struct Learner {
    online: OnlineEnergy,
    tracker: LevelTracker,
    mode: Mode,
    decision: Option<Decision>,
    rejected: u64,
    path: PathBuf,
    seed: u64,
    epsilon: f64,
    rng: Xoshiro256PlusPlus,
    learn_online: bool,
    frozen: bool,
    dirty: bool,
    decision_pub: rosrust::Publisher<miro_rl_msgs::EnergyDecision>,
    status_pub: rosrust::Publisher<miro_rl_msgs::EnergyStatus>,
}

fn train(cfg: &EnergyConfig, seed: u64) -> (OnlineEnergy, f64) {
    let trained = energy::train(cfg, &mut Xoshiro256PlusPlus::seed_from_u64(seed));
    let episodes = trained.episodes.len() as u64;
    (OnlineEnergy::new(trained.table, cfg.clone(), 0.0, false, episodes), trained.final_epsilon)
}

impl Learner {
    fn table_file(&self) -> TableFile {
        energy::table_file(self.online.config(), &self.online.table, self.online.episodes, self.epsilon, self.seed)
    }

    fn save(&mut self) -> Result<String, String> {
        miro_rl_store::save_table(&self.path, &self.table_file()).map_err(|e| e.to_string())?;
        self.dirty = false;
        Ok(format!("saved {}", self.path.display()))
    }

    fn learning(&self) -> bool {
        self.learn_online && !self.frozen
    }

    fn on_voltage(&mut self, raw: f32) {
        let v = match check_voltage(f64::from(raw)) {
            Ok(v) => v,
            Err(e) => {
                self.rejected += 1;
                ros_warn_throttle!(5.0, "ignoring battery reading: {e} ({} refused so far)", self.rejected);
                return;
            }
        };
        let (level, changed) = self.tracker.update(v, &self.online.config().voltage_map);
        if changed {
            self.step(level);
        }
    }

    fn on_mode(&mut self, mode: &str) {
        let mode = match mode {
            "playing" => Mode::Playing,
            "charging" => Mode::Charging,
            other => {
                self.rejected += 1;
                ros_warn_throttle!(5.0, "ignoring motion state with energy mode {other:?}");
                return;
            }
        };
        if mode != self.mode {
            self.mode = mode;
            if let Some(level) = self.tracker.level() {
                self.step(level);
            }
        }
    }

    /// The observed state changed: learn (if learning online) and decide.
    fn step(&mut self, level: u8) {
        self.online.learning = self.learning();
        let voltage = self.tracker.voltage().unwrap_or(f64::NAN);
        let d = self.online.observe(self.mode, level, voltage, &mut self.rng);
        if self.online.learning {
            self.dirty = true;
        }
        // map_or, not is_none_or: that needs Rust 1.82 and the MSRV is 1.80.
        let changed = self.decision.map_or(true, |old| old.action != d.action);
        self.decision = Some(d);
        if changed {
            let reason = self.reason(&d);
            ros_info!("decision: {} ({reason})", d.action.label());
            let msg = miro_rl_msgs::EnergyDecision {
                action: d.action.label().into(),
                mode: d.mode.label().into(),
                level: d.level,
                voltage: d.voltage as f32,
                q_play: d.q_play,
                q_dock: d.q_dock,
                reason,
                ..Default::default()
            };
            if let Err(e) = self.decision_pub.send(msg) {
                ros_warn!("cannot publish the decision: {e}");
            }
        }
        self.publish_status();
    }

    fn reason(&self, d: &Decision) -> String {
        let cmp = if d.q_dock > d.q_play { ">" } else { "<=" };
        let threshold = match energy::threshold(&self.online.table, &self.online.config().voltage_map) {
            Some(t) => match t.voltage {
                Some(v) => format!("learned threshold: go to dock below {v:.2} V (level {})", t.level),
                None => format!("learned threshold: level {}", t.level),
            },
            None => "the table never prefers the dock while playing".into(),
        };
        let explored = if self.online.learning && (d.action == EnergyAction::GoToDock) != (d.q_dock > d.q_play) {
            " [exploring]"
        } else {
            ""
        };
        format!(
            "level {} ({:.2} V) while {}: Q(go_to_dock) {:.1} {cmp} Q(play) {:.1}; {threshold}{explored}",
            d.level,
            d.voltage,
            d.mode.label(),
            d.q_dock,
            d.q_play
        )
    }

    fn publish_status(&self) {
        let (q_play, q_dock) = energy::playing_q(&self.online.table);
        let t = energy::threshold(&self.online.table, &self.online.config().voltage_map);
        let msg = miro_rl_msgs::EnergyStatus {
            mode: self.mode.label().into(),
            level: self.tracker.level().unwrap_or(0),
            voltage: self.tracker.voltage().unwrap_or(f64::NAN) as f32,
            action: self.decision.map(|d| d.action.label().to_string()).unwrap_or_default(),
            q_play: q_play.to_vec(),
            q_dock: q_dock.to_vec(),
            threshold_level: t.map_or(-1, |t| t.level as i8),
            threshold_voltage: t.and_then(|t| t.voltage).map_or(f32::NAN, |v| v as f32),
            epsilon: if self.learning() { self.epsilon } else { 0.0 },
            episodes: self.online.episodes,
            online_updates: self.online.updates,
            learning_online: self.learning(),
            frozen: self.frozen,
            rejected_readings: self.rejected,
            ..Default::default()
        };
        let _ = self.status_pub.send(msg);
    }
}

fn main() {
    common::run("battery_learner", || {
        let cfg: EnergyConfig = common::config_section("~energy", "energy")?;
        let dir = common::data_dir()?;
        let path = PathBuf::from(param("~table_file", dir.join("energy.yaml").to_string_lossy().into_owned())?);
        let seed: u64 = param::<i64>("~seed", 0)?.max(0) as u64;
        let epsilon: f64 = param("~online_epsilon", 0.05)?;
        let learn_online: bool = param("~learn_online", false)?;
        let save_period: f64 = param("~save_period", 60.0)?;
        let status_rate: f64 = param("~status_rate", 1.0)?;
        let smoothing: f64 = param("~voltage_smoothing", 0.2)?;
        let hysteresis: f64 = param("~voltage_hysteresis", 0.02)?;
        // Written so that NaN fails every check.
        let valid = (0.0..=1.0).contains(&epsilon) && smoothing > 0.0 && smoothing <= 1.0 && hysteresis >= 0.0;
        if !valid {
            return Err(StartError(
                "~online_epsilon and ~voltage_smoothing lie in [0, 1], ~voltage_hysteresis >= 0".into(),
            ));
        }
        let online = match miro_rl_store::load_table_if_present(
            &path,
            TableKind::Energy,
            &energy::state_labels(),
            &energy::action_labels(),
        ) {
            Ok(Some((file, table))) => {
                ros_info!("loaded the energy table {} ({} episodes)", path.display(), file.episodes);
                OnlineEnergy::new(table, cfg.clone(), epsilon, false, file.episodes)
            }
            Ok(None) => {
                let (o, _) = train(&cfg, seed);
                ros_info!("no table at {}: trained one in simulation (seed {seed})", path.display());
                o
            }
            Err(e) => return Err(StartError(format!("{e}; move or repair it, or set ~table_file"))),
        };
        let mut online = online;
        online.epsilon = epsilon;
        match energy::threshold(&online.table, &cfg.voltage_map) {
            Some(t) => {
                ros_info!(
                    "learned threshold: dock preferred at level {} and below{}",
                    t.level,
                    t.voltage.map(|v| format!(", i.e. below {v:.2} V")).unwrap_or_default()
                );
            }
            None => {
                ros_warn!("this table never prefers the dock while playing");
            }
        }
        let learner = Arc::new(Mutex::new(Learner {
            online,
            tracker: LevelTracker::new(smoothing, hysteresis),
            mode: Mode::Playing,
            decision: None,
            rejected: 0,
            path,
            seed,
            epsilon,
            rng: Xoshiro256PlusPlus::seed_from_u64(seed.wrapping_add(1)),
            learn_online,
            frozen: false,
            dirty: true,
            decision_pub: latched("energy/decision")?,
            status_pub: latched("energy/status")?,
        }));
        {
            let mut l = learner.lock().unwrap();
            l.save().map_err(StartError)?;
            l.publish_status();
        }
        let l = learner.clone();
        let _battery = rosrust::subscribe("battery_voltage", 10, move |m: std_msgs::Float32| {
            l.lock().unwrap().on_voltage(m.data);
        })?;
        let l = learner.clone();
        let _motion = rosrust::subscribe("motion_state", 10, move |m: miro_rl_msgs::MotionState| {
            l.lock().unwrap().on_mode(&m.energy_mode);
        })?;
        let l = learner.clone();
        let _save = rosrust::service::<std_srvs::Trigger, _>("~save", move |_| Ok(trigger(l.lock().unwrap().save())))?;
        let l = learner.clone();
        let _reset = rosrust::service::<std_srvs::Trigger, _>("~reset", move |_| {
            let mut l = l.lock().unwrap();
            let (mut fresh, _) = train(l.online.config(), l.seed);
            fresh.epsilon = l.epsilon;
            l.online = fresh;
            l.dirty = true;
            ros_info!("reset: the table was re-trained in simulation (seed {})", l.seed);
            let r = l.save().map(|m| format!("re-trained in simulation; {m}"));
            l.publish_status();
            Ok(trigger(r))
        })?;
        let l = learner.clone();
        let _freeze = rosrust::service::<std_srvs::SetBool, _>("~freeze", move |req| {
            let mut l = l.lock().unwrap();
            l.frozen = req.data;
            l.online.forget_step();
            ros_info!("learning {}", if req.data { "frozen: exploit only" } else { "unfrozen" });
            l.publish_status();
            Ok(std_srvs::SetBoolRes { success: true, message: format!("frozen = {}", req.data) })
        })?;
        let clock = common::Clock::start();
        let mut saves = SaveTimer::new(save_period);
        let rate = rosrust::rate(status_rate.clamp(0.1, 50.0));
        while rosrust::is_ok() {
            rate.sleep();
            let mut l = learner.lock().unwrap();
            l.publish_status();
            if saves.due(clock.now()) && l.dirty {
                if let Err(e) = l.save() {
                    ros_warn!("periodic save failed: {e}");
                }
            }
        }
        let mut l = learner.lock().unwrap();
        match l.save() {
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
