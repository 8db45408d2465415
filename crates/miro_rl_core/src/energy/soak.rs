//! A soak without a robot: [`OnlineEnergy`] driving a simulated robot on a simulated battery for
//! many simulated hours, to measure what online learning does (seconds flat, hours of play per
//! charge, the threshold it ends with). Pure: time is the simulation's, the randomness a
//! generator the caller seeds. `tests/energy_online.rs` checks it and
//! `examples/energy_soak.rs` prints its figures (docs/energy-online.md).
//!
//! The robot: when the decision in force is play it plays (leaving the dock first); when it is
//! go to dock it drives to the dock for `drive_seconds`, then stands docked, charging, in mode
//! `charging`, until the decision turns to play. A flat robot cannot move; a flat robot away from
//! the dock is put on the dock by a person after `rescue_after` seconds, so the run goes on and
//! every further failure counts. The learner can be restarted every `restart_every` seconds (a
//! new node on the table learned so far, as after a crash).

use rand::{Rng, RngCore};

use super::{EnergyAction, Mode, OnlineEnergy, Rule, MAX_LEVEL};
use crate::time::RosTime;

/// What the robot does during a time slice.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Activity {
    Play,
    /// Driving to the dock.
    Drive,
    /// Standing on the dock, plugged in.
    Docked,
    /// Flat: not moving, not charging.
    Flat,
}

/// A battery the soak can run on.
pub trait Battery {
    /// Advances the battery by `dt` seconds of `what`.
    fn advance(&mut self, what: Activity, dt: f64);
    /// A reading, volts.
    fn voltage(&mut self, rng: &mut dyn RngCore) -> f64;
    fn is_flat(&self) -> bool;
    /// State of charge, 0..=1 (for the report only).
    fn charge(&self) -> f64;
}

/// A battery whose voltage is linear in its charge, `empty_voltage` flat to `full_voltage` full,
/// as the mock's (`miro_e::world::BatteryModel`): drains in `play_seconds` playing
/// (`drive_drain_seconds` driving), fills in `charge_seconds` docked.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearBattery {
    pub charge: f64,
    pub empty_voltage: f64,
    pub full_voltage: f64,
    pub play_seconds: f64,
    pub drive_drain_seconds: f64,
    pub charge_seconds: f64,
    /// Uniform noise of the reading, +- volts.
    pub noise: f64,
}

impl Default for LinearBattery {
    /// The mock's defaults: 4.0 V flat to 5.4 V full, flat to full in 5 h docked, full to flat in
    /// 6 h at full effort (driving) and, at play's effort (about 0.4, half the drain standing
    /// still), in about 8.5 h.
    fn default() -> Self {
        LinearBattery {
            charge: 1.0,
            empty_voltage: 4.0,
            full_voltage: 5.4,
            play_seconds: 8.5 * 3600.0,
            drive_drain_seconds: 6.0 * 3600.0,
            charge_seconds: 5.0 * 3600.0,
            noise: 0.005,
        }
    }
}

impl Battery for LinearBattery {
    fn advance(&mut self, what: Activity, dt: f64) {
        let d = match what {
            Activity::Play => -dt / self.play_seconds,
            Activity::Drive => -dt / self.drive_drain_seconds,
            Activity::Docked => dt / self.charge_seconds,
            Activity::Flat => 0.0,
        };
        self.charge = (self.charge + d).clamp(0.0, 1.0);
    }

    fn voltage(&mut self, rng: &mut dyn RngCore) -> f64 {
        let noise = if self.noise > 0.0 { rng.gen_range(-self.noise..=self.noise) } else { 0.0 };
        self.empty_voltage + (self.full_voltage - self.empty_voltage) * self.charge + noise
    }

    fn is_flat(&self) -> bool {
        self.charge <= 0.0
    }

    fn charge(&self) -> f64 {
        self.charge
    }
}

/// How a soak runs.
#[derive(Debug, Clone, PartialEq)]
pub struct SoakConfig {
    /// Simulated hours.
    pub hours: f64,
    /// Seconds between battery readings (and the time slice of the simulation).
    pub reading_period: f64,
    /// Seconds the drive to the dock takes.
    pub drive_seconds: f64,
    /// Seconds a flat robot away from the dock waits before a person puts it on the dock.
    pub rescue_after: f64,
    /// Seconds between restarts of the learner (None: never).
    pub restart_every: Option<f64>,
}

impl Default for SoakConfig {
    fn default() -> Self {
        SoakConfig {
            hours: 100.0,
            reading_period: 10.0,
            drive_seconds: 120.0,
            rescue_after: 3600.0,
            restart_every: None,
        }
    }
}

/// What a soak measured.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SoakReport {
    pub flat_seconds: f64,
    /// Times the battery ran flat.
    pub flat_events: u32,
    pub play_seconds: f64,
    pub charge_seconds: f64,
    /// Dock visits (arrivals at the dock).
    pub dock_visits: u32,
    /// The lowest state of charge seen.
    pub lowest_charge: f64,
    /// Times the safety rule took over (a decision set by it after one that was not).
    pub safety_takeovers: u32,
    /// The learned threshold level at the end (`None`: the table never prefers the dock).
    pub threshold: Option<u8>,
    /// The levels the robot was at when it set off for the dock, counted per level 0..=6.
    pub went_to_dock_at: [u32; MAX_LEVEL as usize + 1],
    /// The levels at which the robot left the dock, counted per level 0..=6.
    pub left_dock_at: [u32; MAX_LEVEL as usize + 1],
    /// Q-updates made online.
    pub updates: u64,
    /// The measured step, seconds.
    pub step_seconds: Option<f64>,
    pub restarts: u32,
}

impl SoakReport {
    /// Hours of play per dock visit.
    pub fn play_hours_per_charge(&self) -> f64 {
        self.play_seconds / 3600.0 / f64::from(self.dock_visits.max(1))
    }
}

/// Runs `online` on `battery` for `cfg.hours` simulated hours from ROS time `start`.
pub fn soak<B: Battery, R: Rng>(
    online: &mut OnlineEnergy,
    battery: &mut B,
    cfg: &SoakConfig,
    start: RosTime,
    rng: &mut R,
) -> SoakReport {
    let mut r = SoakReport { lowest_charge: battery.charge(), ..Default::default() };
    let dt = cfg.reading_period;
    let slices = (cfg.hours * 3600.0 / dt).ceil() as u64;
    let mut docked = false;
    let mut drive_left: Option<f64> = None;
    let mut flat_for = 0.0;
    let mut last_restart = start;
    let mut updates_before_restart = 0;
    for i in 0..slices {
        let now = start + i as f64 * dt;
        if cfg.restart_every.is_some_and(|p| now - last_restart >= p) {
            last_restart = now;
            r.restarts += 1;
            updates_before_restart += online.updates();
            let table = online.table().clone();
            *online =
                OnlineEnergy::new(table, online.config().clone(), online.online_config().clone(), online.episodes());
            if docked {
                online.set_mode(Mode::Charging, rng);
            }
        }
        let was_safety = rule_in_force(online) == Some(Rule::Safety);
        online.reading_at(battery.voltage(rng), now, rng);
        let action = online.decision().map_or(EnergyAction::Play, |d| d.action);
        let level = online.status().level.unwrap_or(0) as usize;
        let what = if battery.is_flat() && !docked {
            flat_for += dt;
            if flat_for == dt {
                r.flat_events += 1;
            }
            if flat_for >= cfg.rescue_after {
                docked = true;
                drive_left = None;
                online.set_mode(Mode::Charging, rng);
            }
            Activity::Flat
        } else {
            flat_for = 0.0;
            match action {
                EnergyAction::Play => {
                    drive_left = None;
                    if docked {
                        docked = false;
                        r.left_dock_at[level] += 1;
                        online.set_mode(Mode::Playing, rng);
                    }
                    Activity::Play
                }
                EnergyAction::GoToDock if docked => Activity::Docked,
                EnergyAction::GoToDock => {
                    let left = drive_left.unwrap_or_else(|| {
                        r.went_to_dock_at[level] += 1;
                        cfg.drive_seconds
                    }) - dt;
                    drive_left = Some(left);
                    if left <= 0.0 {
                        docked = true;
                        drive_left = None;
                        r.dock_visits += 1;
                        online.set_mode(Mode::Charging, rng);
                    }
                    Activity::Drive
                }
            }
        };
        if !was_safety && rule_in_force(online) == Some(Rule::Safety) {
            r.safety_takeovers += 1;
        }
        match what {
            Activity::Play => r.play_seconds += dt,
            Activity::Docked => r.charge_seconds += dt,
            _ => {}
        }
        if battery.is_flat() {
            r.flat_seconds += dt;
        }
        battery.advance(what, dt);
        r.lowest_charge = r.lowest_charge.min(battery.charge());
    }
    r.threshold = online.threshold().map(|t| t.level);
    r.updates = updates_before_restart + online.updates();
    r.step_seconds = online.step_seconds();
    r
}

fn rule_in_force(online: &OnlineEnergy) -> Option<Rule> {
    online.decision().and_then(|d| d.rule)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::energy::{EnergyConfig, OnlineConfig, LEVELS};
    use crate::qtable::QTable;
    use rand::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

    #[test]
    fn the_linear_battery_drains_and_fills() {
        let mut b = LinearBattery { noise: 0.0, ..Default::default() };
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(0);
        assert_eq!(b.voltage(&mut rng), 5.4);
        b.advance(Activity::Play, b.play_seconds / 2.0);
        assert!((b.voltage(&mut rng) - 4.7).abs() < 1e-12);
        b.advance(Activity::Drive, 1e9);
        assert!(b.is_flat() && b.voltage(&mut rng) == 4.0);
        b.advance(Activity::Flat, 100.0);
        assert!(b.is_flat());
        b.advance(Activity::Docked, 1e9);
        assert_eq!(b.charge(), 1.0);
    }

    #[test]
    fn a_robot_that_would_never_dock_is_sent_by_the_safety_rule() {
        // A table that prefers play everywhere never docks by itself: the safety rule still sends
        // it to charge, and the soak counts no flat time.
        let mut t = QTable::new(2 * LEVELS, 2);
        for s in 0..2 * LEVELS {
            t.set(s, 0, 1.0);
        }
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(0);
        let mut o = OnlineEnergy::new(t, EnergyConfig::default(), OnlineConfig::default(), 200);
        let c = SoakConfig { hours: 30.0, ..Default::default() };
        let r = soak(&mut o, &mut LinearBattery::default(), &c, RosTime::from_secs(0.0), &mut rng);
        assert_eq!(r.flat_seconds, 0.0, "{r:?}");
        assert!(r.safety_takeovers >= 2 && r.dock_visits >= 2, "{r:?}");
        // A drive longer than level 0 lasts runs flat even so, and the soak sees it.
        let c = SoakConfig { hours: 30.0, drive_seconds: 4.0 * 3600.0, ..Default::default() };
        let r = soak(&mut o, &mut LinearBattery::default(), &c, RosTime::from_secs(0.0), &mut rng);
        assert!(r.flat_seconds > 0.0 && r.flat_events > 0, "{r:?}");
    }
}
