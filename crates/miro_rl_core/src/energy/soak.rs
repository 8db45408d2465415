//! A soak without a robot: [`OnlineEnergy`] driving a simulated robot on a [`Battery`] for many
//! simulated hours, to measure what online learning does to the battery (seconds flat, hours of
//! play per charge, the threshold it ends with). Shared by the core's tests (with the simple
//! [`LinearBattery`]) and by `crates/miro_e/examples/online_soak.rs` (with the mock's battery).
//!
//! The robot: when the decision is play it plays (leaving the dock first); when it is go to dock it
//! drives to the dock for `drive_seconds`, then stands docked, charging, and is in mode
//! `charging` until the decision turns to play. A flat robot cannot move; a flat robot away from
//! the dock is carried to the dock after `rescue_after` seconds (a person notices), so the run
//! goes on and every further failure counts.

use rand::Rng;

use super::{EnergyAction, Mode, OnlineEnergy, MAX_LEVEL};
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
    fn voltage(&mut self, rng: &mut dyn rand::RngCore) -> f64;
    fn is_flat(&self) -> bool;
    /// State of charge, 0..=1 (for the report only).
    fn charge(&self) -> f64;
}

/// A battery whose voltage is linear in its charge: `empty_voltage` flat, `full_voltage` full.
/// Drains in `play_seconds` playing (`drive_seconds` driving), fills in `charge_seconds` docked.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearBattery {
    pub charge: f64,
    pub empty_voltage: f64,
    pub full_voltage: f64,
    pub play_seconds: f64,
    pub drive_seconds: f64,
    pub charge_seconds: f64,
    /// Uniform noise of the reading, +- volts.
    pub noise: f64,
}

impl Default for LinearBattery {
    /// The mock's defaults at play effort: full to flat in about 8.5 h playing (6 h at full
    /// effort), flat to full in 5 h, 4.0 V flat to 5.4 V full.
    fn default() -> Self {
        LinearBattery {
            charge: 1.0,
            empty_voltage: 4.0,
            full_voltage: 5.4,
            play_seconds: 8.5 * 3600.0,
            drive_seconds: 6.0 * 3600.0,
            charge_seconds: 5.0 * 3600.0,
            noise: 0.005,
        }
    }
}

impl Battery for LinearBattery {
    fn advance(&mut self, what: Activity, dt: f64) {
        let d = match what {
            Activity::Play => -dt / self.play_seconds,
            Activity::Drive => -dt / self.drive_seconds,
            Activity::Docked => dt / self.charge_seconds,
            Activity::Flat => 0.0,
        };
        self.charge = (self.charge + d).clamp(0.0, 1.0);
    }

    fn voltage(&mut self, rng: &mut dyn rand::RngCore) -> f64 {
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
}

impl Default for SoakConfig {
    fn default() -> Self {
        SoakConfig { hours: 100.0, reading_period: 10.0, drive_seconds: 30.0, rescue_after: 3600.0 }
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
    /// Decisions taken by the safety rule.
    pub safety_decisions: u32,
    /// The learned threshold level at the end (`None`: the table never prefers the dock).
    pub threshold: Option<u8>,
    /// The levels at which the robot left the dock, counted per level 0..=6.
    pub left_dock_at: [u32; MAX_LEVEL as usize + 1],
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
    let steps = (cfg.hours * 3600.0 / dt).ceil() as u64;
    let mut docked = false;
    let mut drive_left = 0.0;
    let mut flat_for = 0.0;
    let mut action = EnergyAction::Play;
    for i in 0..steps {
        let now = RosTime::from_secs(start.secs() + i as f64 * dt);
        let v = battery.voltage(rng);
        if let Some(s) = online.reading_at(v, now, rng) {
            action = note(&mut r, &s, action);
        }
        // The robot acts on the decision in force.
        let what = if battery.is_flat() && !docked {
            flat_for += dt;
            if flat_for == dt {
                r.flat_events += 1;
            }
            r.flat_seconds += dt;
            if flat_for >= cfg.rescue_after {
                docked = true;
                if let Some(s) = online.set_mode(Mode::Charging, rng) {
                    action = note(&mut r, &s, action);
                }
            }
            Activity::Flat
        } else {
            flat_for = 0.0;
            match action {
                EnergyAction::Play => {
                    if docked {
                        docked = false;
                        let level = online.status().level.unwrap_or(0);
                        r.left_dock_at[level as usize] += 1;
                        if let Some(s) = online.set_mode(Mode::Playing, rng) {
                            action = note(&mut r, &s, action);
                        }
                    }
                    Activity::Play
                }
                EnergyAction::GoToDock if docked => Activity::Docked,
                EnergyAction::GoToDock => {
                    if drive_left <= 0.0 {
                        drive_left = cfg.drive_seconds;
                    }
                    drive_left -= dt;
                    if drive_left <= 0.0 {
                        docked = true;
                        r.dock_visits += 1;
                        if let Some(s) = online.set_mode(Mode::Charging, rng) {
                            action = note(&mut r, &s, action);
                        }
                    }
                    Activity::Drive
                }
            }
        };
        match what {
            Activity::Play => r.play_seconds += dt,
            Activity::Docked => r.charge_seconds += dt,
            _ => {}
        }
        if battery.is_flat() && docked {
            r.flat_seconds += dt;
        }
        battery.advance(what, dt);
        r.lowest_charge = r.lowest_charge.min(battery.charge());
    }
    r.threshold = online.threshold().map(|t| t.level);
    r
}

/// Counts a step's decision; returns the action now in force.
fn note(r: &mut SoakReport, s: &super::Step, _before: EnergyAction) -> EnergyAction {
    if s.decision.rule == Some(super::Rule::Safety) {
        r.safety_decisions += 1;
    }
    s.decision.action
}
