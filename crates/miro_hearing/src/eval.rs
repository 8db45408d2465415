//! Measuring the hearing on synthetic audio: one sound from a known direction at a known SNR,
//! and the error of what was heard. Used by the tests, the `direction_table` example and the
//! benchmark.

use miro_rl_core::time::RosTime;

use crate::config::HearingConfig;
use crate::geometry::wrap_angle;
use crate::hearing::{Event, Hearing, Input, Sound};
use crate::synth::{level_for_snr, RobotPose, Source, Synth, SynthConfig};

/// What kind of sound a trial plays.
#[derive(Debug, Clone, PartialEq)]
pub enum Kind {
    /// 150 ms of white noise (a clap, a knock).
    Noise,
    /// 400 ms of a voice-like harmonic tone at this fundamental (Hz).
    Voice(f64),
    /// These samples (20 kHz).
    Samples(Vec<f32>),
}

#[derive(Debug, Clone, PartialEq)]
pub struct Trial {
    pub kind: Kind,
    /// True direction, body frame (rad).
    pub azimuth: f64,
    /// Horizontal distance (m); the source is at the ears' height.
    pub distance: f64,
    /// Signal RMS over noise RMS at the microphones (dB).
    pub snr_db: f64,
    pub head_yaw: f64,
    /// The floor's reflection coefficient in the synth (0: free field).
    pub floor_reflection: f64,
    pub seed: u64,
}

impl Trial {
    pub fn new(kind: Kind, azimuth_deg: f64, snr_db: f64, seed: u64) -> Self {
        Trial {
            kind,
            azimuth: azimuth_deg.to_radians(),
            distance: 1.5,
            snr_db,
            head_yaw: 0.0,
            floor_reflection: 0.0,
            seed,
        }
    }
}

/// The result of one trial: the first sound heard within 0.3 s of the true onset, if any.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    pub sound: Option<Sound>,
    /// Sounds reported outside the true onset's neighbourhood (false alarms).
    pub false_alarms: usize,
}

impl Outcome {
    /// Absolute error of the left/right (lateral) angle, degrees: front/back confusions ignored
    /// (both angles folded into [-90, 90] relative to the head).
    pub fn lateral_error_deg(&self, t: &Trial) -> Option<f64> {
        let s = self.sound.as_ref()?;
        let fold = |a: f64| wrap_angle(a - t.head_yaw).sin().asin();
        Some((fold(s.azimuth) - fold(t.azimuth)).abs().to_degrees())
    }

    /// Absolute error of the full azimuth, degrees (a front/back confusion counts in full).
    pub fn error_deg(&self, t: &Trial) -> Option<f64> {
        let s = self.sound.as_ref()?;
        Some(wrap_angle(s.azimuth - t.azimuth).abs().to_degrees())
    }

    /// Whether the reported azimuth is on the right side (front or back of the head), resolved or
    /// not (an unresolved sound is reported in front).
    pub fn side_right(&self, t: &Trial) -> Option<bool> {
        let s = self.sound.as_ref()?;
        let front = |a: f64| wrap_angle(a - t.head_yaw).cos() >= 0.0;
        Some(front(s.azimuth) == front(t.azimuth))
    }

    /// Whether the sound was put on the right side (front or back of the head), if resolved.
    pub fn front_back_right(&self, t: &Trial) -> Option<bool> {
        let s = self.sound.as_ref()?;
        if !s.front_back_resolved {
            return None;
        }
        let front = |a: f64| wrap_angle(a - t.head_yaw).cos() >= 0.0;
        Some(front(s.azimuth) == front(t.azimuth))
    }
}

/// Plays the trial's sound once (onset at 0.5 s after 0.5 s of background) and listens.
pub fn run(trial: &Trial, cfg: &HearingConfig, noise_rms: f64) -> Outcome {
    let synth_cfg = SynthConfig { noise_rms, floor_reflection: trial.floor_reflection, ..SynthConfig::default() };
    let ear_height = synth_cfg.mics.ear_height();
    let pose = RobotPose { head_yaw: trial.head_yaw, ..RobotPose::default() };
    let position = pose.point_at(trial.azimuth, trial.distance, ear_height);
    let level = level_for_snr(trial.snr_db, noise_rms, trial.distance);
    let onset = 0.5;
    let source = match &trial.kind {
        Kind::Noise => Source::noise_burst(position, onset, 0.15, level, trial.seed ^ 0x5eed),
        Kind::Voice(f0) => Source::voice(position, onset, 0.4, level, *f0),
        Kind::Samples(x) => Source::from_samples(position, onset, level, x),
    };
    let end = onset + source.duration() + 0.3;
    let mut synth = Synth::new(synth_cfg, trial.seed);
    let mut hearing = Hearing::new(cfg.clone());
    let mut events = Vec::new();
    hearing.handle(Input::HeadYaw(trial.head_yaw), RosTime::from_secs(0.0), &mut events);
    let sources = [source];
    while synth.time() < end {
        let block = synth.block(&sources, &pose);
        hearing.handle(Input::Mics(&block), RosTime::from_secs(synth.now()), &mut events);
    }
    let mut sound = None;
    let mut false_alarms = 0;
    // The sound's arrival at the ears is ~4.4 ms after it starts at 1.5 m.
    for e in events {
        if let Event::Sound(s) = e {
            let t = s.t.secs();
            if sound.is_none() && (t - onset).abs() < 0.3 {
                sound = Some(s);
            } else if (t - onset) < -0.05 || t > onset + (end - onset) {
                false_alarms += 1;
            }
        }
    }
    Outcome { sound, false_alarms }
}

/// Summary of many trials.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Tally {
    pub trials: usize,
    pub detected: usize,
    /// Mean absolute lateral error over the detected, degrees.
    pub mean_lateral_error: f64,
    /// Mean absolute full-azimuth error over the detected, degrees.
    pub mean_error: f64,
    /// Of the detected, how many had front/back resolved, and how many of those were right.
    pub resolved: usize,
    pub front_back_right: usize,
    /// Of the detected, how many were reported on the right side (front/back), resolved or not.
    pub side_right: usize,
    pub false_alarms: usize,
}

impl Tally {
    pub fn add(&mut self, t: &Trial, o: &Outcome) {
        self.trials += 1;
        self.false_alarms += o.false_alarms;
        if let (Some(lat), Some(full)) = (o.lateral_error_deg(t), o.error_deg(t)) {
            let n = self.detected as f64;
            self.mean_lateral_error = (self.mean_lateral_error * n + lat) / (n + 1.0);
            self.mean_error = (self.mean_error * n + full) / (n + 1.0);
            self.detected += 1;
        }
        if o.side_right(t) == Some(true) {
            self.side_right += 1;
        }
        if let Some(right) = o.front_back_right(t) {
            self.resolved += 1;
            self.front_back_right += right as usize;
        }
    }

    pub fn detection_rate(&self) -> f64 {
        self.detected as f64 / self.trials.max(1) as f64
    }

    /// Right among the resolved.
    pub fn front_back_rate(&self) -> f64 {
        self.front_back_right as f64 / self.resolved.max(1) as f64
    }

    /// Right side among all detected (unresolved ones count as reported in front).
    pub fn side_rate(&self) -> f64 {
        self.side_right as f64 / self.detected.max(1) as f64
    }
}

/// Whether the microphone geometry can tell front from back at this azimuth: away from the
/// ear axis by at least 20 degrees (the region the acceptance figure counts).
pub fn front_back_possible(azimuth: f64, head_yaw: f64) -> bool {
    wrap_angle(azimuth - head_yaw).cos().abs() >= 70f64.to_radians().cos() - 1e-9
}
