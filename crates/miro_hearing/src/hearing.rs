//! The hearing state machine: microphone blocks in, sound events out.

use std::f64::consts::PI;

use miro_rl_core::time::{Clocked, RosTime};
use serde::{Serialize, Serializer};
use thiserror::Error;

use crate::config::{HearingConfig, WhileMoving};
use crate::gcc::{CrossSpectrum, Gcc};
use crate::geometry::{
    direction, far_field_tdoa, wrap_angle, MicArray, BLOCK_LEN, BLOCK_SAMPLES, BLOCK_SECONDS, CENTRE, CHANNELS, LEFT,
    RIGHT, SAMPLE_RATE, TAIL,
};
pub use crate::motors::Motors;

/// What the hearing is told. `now` comes with it, in ROS time: the hearing's clock is the one
/// its sounds are stamped with (the node places the blocks in ROS time by their arrival, see
/// [`crate::clock::BlockClock`]; a recording is heard on a timeline from 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Input<'a> {
    /// One `sensors/mics` message: 2000 samples, channel-major L, R, C, T, 500 each. `now` is
    /// the time just after its last sample (the block covers `[now - 0.025 s, now)`).
    Mics(&'a [i16]),
    /// The motors' activity from `now` on (held until told otherwise).
    Motors(Motors),
    /// The head's yaw joint angle (rad, positive left) from `now` on; azimuths are reported in
    /// the body frame, so the ear axis is turned by it.
    HeadYaw(f64),
}

/// Why a block (or an input) was refused. A refused block is not heard, and breaks the
/// stream's continuity: an onset in progress is dropped.
#[derive(Debug, Clone, PartialEq, Error, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Refusal {
    #[error("a mics block has {got} samples, not 2000 (4 channels x 500)")]
    WrongLength { got: usize },
    #[error("channel {channel} is saturated: {fraction:.0}% of its samples at full scale", fraction = 100.0 * fraction)]
    Saturated { channel: usize, fraction: f64 },
    #[error("channel {channel} is stuck at {value} while the others vary (a dead microphone?)")]
    DeadChannel { channel: usize, value: i16 },
    #[error("the time {now} is not after the previous block's {previous}")]
    TimeNotIncreasing {
        #[serde(serialize_with = "secs")]
        now: RosTime,
        #[serde(serialize_with = "secs")]
        previous: RosTime,
    },
    #[error("the time or head yaw {value} is not a finite number")]
    NotFinite { value: f64 },
}

/// A detected sound.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Sound {
    /// Time of the onset (the stamp of its `sound` message).
    #[serde(serialize_with = "secs")]
    pub t: RosTime,
    /// Direction in the body frame (rad): 0 straight ahead, positive to the robot's left, in
    /// (-pi, pi]. When front/back is not resolved this is the front candidate (relative to the head).
    pub azimuth: f64,
    /// The same relative to the head (the ear axis), rad.
    pub azimuth_head: f64,
    /// Not measured: the four microphones cannot tell elevation from front/back (always None).
    pub elevation: Option<f64>,
    /// Mean |x| of the two ears over the analysis window, fraction of full scale.
    pub level: f64,
    /// 0..1: the normalised GCC peak, times the signal's share of the window's power, times
    /// (1 - half the second peak's ratio to the first).
    pub confidence: f64,
    /// Whether the centre/tail microphones told front from back (else `azimuth` assumes front).
    pub front_back_resolved: bool,
    /// The ears' time difference `t_left - t_right`, samples (positive: heard on the right first).
    pub lag_samples: f64,
    /// Window power over the background, dB.
    pub snr_db: f64,
    /// Heard while (or just after) the robot's motors ran, or they were reported running before
    /// its analysis window closed; only with `while_moving: flag`.
    pub during_motion: bool,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "event", rename_all = "snake_case")]
pub enum Event {
    Sound(Sound),
    /// Once per accepted block: mean |x| of each channel (L, R, C, T), fraction of full scale.
    Level {
        /// The block's start.
        #[serde(serialize_with = "secs")]
        t: RosTime,
        mean_abs: [f64; CHANNELS],
    },
    Refused {
        #[serde(serialize_with = "secs")]
        t: RosTime,
        reason: Refusal,
    },
}

/// A time as its seconds, in serialised events.
fn secs<S: Serializer>(t: &RosTime, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_f64(t.secs())
}

#[derive(Debug, Clone, Copy)]
struct Pending {
    t: RosTime,
    /// Stream index of the onset sample.
    index: u64,
    background: f64,
    during_motion: bool,
}

/// Counts since creation.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct Stats {
    pub blocks: u64,
    pub refused: u64,
    pub onsets: u64,
    pub sounds: u64,
    /// Onsets dropped because the motors were running (`while_moving: ignore`).
    pub ignored_moving: u64,
    /// Onsets analysed but under `min_confidence`.
    pub low_confidence: u64,
}

/// MiRo-E's ears. Feed it every mics block and every change of motor activity or head yaw.
pub struct Hearing {
    cfg: HearingConfig,
    mics: MicArray,
    head_yaw: f64,
    moving: bool,
    /// When the motors last stopped (None: never ran).
    stopped_at: Option<RosTime>,
    ring: [Vec<f32>; CHANNELS],
    /// Samples written since creation (the stream index of the next sample).
    total: u64,
    /// Stream index from which the ring holds contiguous audio.
    valid_from: u64,
    last_now: Option<RosTime>,
    fast: f64,
    background: f64,
    /// Samples heard since the background was initialised.
    warm: u64,
    last_onset: Option<RosTime>,
    pending: Option<Pending>,
    gcc: Gcc,
    cross: CrossSpectrum,
    window: [Vec<f32>; CHANNELS],
    stats: Stats,
}

const FULL_SCALE: f32 = 32768.0;
/// No onset until the background has been measured over this many samples.
const WARM_UP: u64 = 2 * BLOCK_SAMPLES as u64;

impl Hearing {
    /// Ears with MiRo-E's microphone positions. `cfg` must have been validated.
    pub fn new(cfg: HearingConfig) -> Self {
        Self::with_mics(cfg, MicArray::miro_e())
    }

    pub fn with_mics(cfg: HearingConfig, mics: MicArray) -> Self {
        let ring_len = cfg.ring_samples();
        let gcc = Gcc::new(cfg.window, cfg.band_low_hz, cfg.band_high_hz, cfg.phat_beta);
        Hearing {
            window: std::array::from_fn(|_| vec![0.0; cfg.window]),
            cfg,
            mics,
            head_yaw: 0.0,
            moving: false,
            stopped_at: None,
            ring: std::array::from_fn(|_| vec![0.0; ring_len]),
            total: 0,
            valid_from: 0,
            last_now: None,
            fast: 0.0,
            background: 0.0,
            warm: 0,
            last_onset: None,
            pending: None,
            gcc,
            cross: CrossSpectrum::default(),
            stats: Stats::default(),
        }
    }

    pub fn config(&self) -> &HearingConfig {
        &self.cfg
    }

    pub fn stats(&self) -> Stats {
        self.stats
    }

    /// The background power level (mean square of the ears, full scale 1).
    pub fn background(&self) -> f64 {
        self.background
    }

    /// Handles one input; events go to `out` (a Level per accepted block, a Sound once an
    /// onset's analysis window is complete, a Refused for input that cannot be used).
    pub fn handle(&mut self, input: Input<'_>, now: RosTime, out: &mut Vec<Event>) {
        if !now.is_finite() {
            // A block at no time is not heard, and breaks the stream like any refused block.
            if matches!(input, Input::Mics(_)) {
                self.break_continuity();
            }
            self.refuse(now, Refusal::NotFinite { value: now.secs() }, out);
            return;
        }
        match input {
            Input::Motors(m) => {
                if self.moving && !m.any() {
                    self.stopped_at = Some(now);
                }
                self.moving = m.any();
            }
            Input::HeadYaw(y) => {
                if y.is_finite() {
                    self.head_yaw = y;
                } else {
                    self.refuse(now, Refusal::NotFinite { value: y }, out);
                }
            }
            Input::Mics(samples) => self.block(samples, now, out),
        }
    }

    fn refuse(&mut self, now: RosTime, reason: Refusal, out: &mut Vec<Event>) {
        self.stats.refused += 1;
        out.push(Event::Refused { t: now, reason });
    }

    fn break_continuity(&mut self) {
        self.pending = None;
        self.valid_from = self.total;
    }

    fn check_block(&self, samples: &[i16]) -> Result<(), Refusal> {
        if samples.len() != BLOCK_LEN {
            return Err(Refusal::WrongLength { got: samples.len() });
        }
        let mut constant = [None; CHANNELS];
        for c in 0..CHANNELS {
            let ch = &samples[c * BLOCK_SAMPLES..(c + 1) * BLOCK_SAMPLES];
            let sat = ch.iter().filter(|&&x| x == i16::MAX || x == i16::MIN).count();
            let fraction = sat as f64 / BLOCK_SAMPLES as f64;
            if fraction > self.cfg.max_saturated_fraction {
                return Err(Refusal::Saturated { channel: c, fraction });
            }
            if ch.iter().all(|&x| x == ch[0]) {
                constant[c] = Some(ch[0]);
            }
        }
        if constant.iter().any(Option::is_none) {
            if let Some((channel, value)) = constant.iter().enumerate().find_map(|(c, v)| v.map(|v| (c, v))) {
                return Err(Refusal::DeadChannel { channel, value });
            }
        }
        Ok(())
    }

    fn block(&mut self, samples: &[i16], now: RosTime, out: &mut Vec<Event>) {
        if let Some(prev) = self.last_now {
            if now <= prev {
                // Refused, and the stream broken: the audio round it is no longer known to be
                // contiguous, so an onset in progress is dropped (nothing half-heard).
                self.refuse(now, Refusal::TimeNotIncreasing { now, previous: prev }, out);
                self.break_continuity();
                return;
            }
        }
        if let Err(reason) = self.check_block(samples) {
            self.refuse(now, reason, out);
            self.break_continuity();
            self.last_now = Some(now);
            return;
        }
        // A gap (a lost message) breaks the stream: the ring's older audio is no longer adjacent.
        if let Some(prev) = self.last_now {
            if (now - prev - BLOCK_SECONDS).abs() > 0.5 * BLOCK_SECONDS {
                self.break_continuity();
            }
        }
        self.last_now = Some(now);
        self.stats.blocks += 1;
        let t0 = now - BLOCK_SECONDS;
        let mut mean_abs = [0.0; CHANNELS];
        let ring_len = self.ring[0].len();
        let start = (self.total % ring_len as u64) as usize;
        for c in 0..CHANNELS {
            let ch = &samples[c * BLOCK_SAMPLES..(c + 1) * BLOCK_SAMPLES];
            let mut sum = 0.0f64;
            for (i, &x) in ch.iter().enumerate() {
                let v = x as f32 / FULL_SCALE;
                sum += v.abs() as f64;
                self.ring[c][(start + i) % ring_len] = v;
            }
            mean_abs[c] = sum / BLOCK_SAMPLES as f64;
        }
        out.push(Event::Level { t: t0, mean_abs });
        self.detect_onsets(samples, t0);
        self.total += BLOCK_SAMPLES as u64;
        if let Some(p) = self.pending {
            let end = p.index.saturating_sub(self.cfg.pre_onset as u64) + self.cfg.window as u64;
            if self.total >= end {
                self.pending = None;
                self.analyse(p, out);
            }
        }
    }

    fn detect_onsets(&mut self, samples: &[i16], t0: RosTime) {
        let a_fast = 1.0 - (-1.0 / (self.cfg.fast_time_constant * SAMPLE_RATE)).exp();
        let a_slow = 1.0 - (-1.0 / (self.cfg.background_time_constant * SAMPLE_RATE)).exp();
        let ratio = 10f64.powf(self.cfg.onset_threshold_db / 10.0);
        let floor = self.cfg.min_level * self.cfg.min_level;
        let l = &samples[LEFT * BLOCK_SAMPLES..(LEFT + 1) * BLOCK_SAMPLES];
        let r = &samples[RIGHT * BLOCK_SAMPLES..(RIGHT + 1) * BLOCK_SAMPLES];
        if self.warm == 0 {
            let p = l.iter().zip(r).map(|(&a, &b)| power(a, b)).sum::<f64>() / BLOCK_SAMPLES as f64;
            self.fast = p;
            self.background = p;
        }
        for i in 0..BLOCK_SAMPLES {
            let p = power(l[i], r[i]);
            self.fast += a_fast * (p - self.fast);
            let above = self.fast > ratio * self.background && self.fast > floor;
            // The background follows ten times slower while a sound is above the threshold.
            let a = if above { 0.1 * a_slow } else { a_slow };
            self.background += a * (p - self.background);
            self.warm += 1;
            if !above || self.warm < WARM_UP {
                continue;
            }
            let t = t0 + i as f64 / SAMPLE_RATE;
            if self.last_onset.is_some_and(|last| t - last < self.cfg.refractory) || self.pending.is_some() {
                continue;
            }
            self.last_onset = Some(t);
            self.stats.onsets += 1;
            let during_motion = self.moving || self.stopped_at.is_some_and(|s| t - s < self.cfg.motor_holdoff);
            if during_motion && self.cfg.while_moving == WhileMoving::Ignore {
                self.stats.ignored_moving += 1;
                continue;
            }
            self.pending =
                Some(Pending { t, index: self.total + i as u64, background: self.background, during_motion });
        }
    }

    fn analyse(&mut self, mut p: Pending, out: &mut Vec<Event>) {
        // The motors' start is reported late (odometry comes after the audio it goes with): an
        // onset whose window closes with the motors running, or after they ran, was them starting.
        if !p.during_motion && (self.moving || self.stopped_at.is_some_and(|s| s >= p.t)) {
            if self.cfg.while_moving == WhileMoving::Ignore {
                self.stats.ignored_moving += 1;
                return;
            }
            p.during_motion = true;
        }
        let w = self.cfg.window;
        let start = p.index.saturating_sub(self.cfg.pre_onset as u64).max(self.valid_from);
        let ring_len = self.ring[0].len() as u64;
        if start + w as u64 > self.total || start + ring_len < self.total {
            return; // Not contiguous (cannot happen with a validated config).
        }
        for c in 0..CHANNELS {
            for i in 0..w {
                self.window[c][i] = self.ring[c][((start + i as u64) % ring_len) as usize];
            }
        }
        let (mut pw, mut level) = (0.0f64, 0.0f64);
        for i in 0..w {
            let (a, b) = (self.window[LEFT][i] as f64, self.window[RIGHT][i] as f64);
            pw += 0.5 * (a * a + b * b);
            level += 0.5 * (a.abs() + b.abs());
        }
        pw /= w as f64;
        level /= w as f64;
        self.gcc.load([&self.window[0], &self.window[1], &self.window[2], &self.window[3]]);

        let c = self.cfg.speed_of_sound;
        let pos = self.mics.positions(self.head_yaw);
        let d = ((pos[LEFT][0] - pos[RIGHT][0]).powi(2) + (pos[LEFT][1] - pos[RIGHT][1]).powi(2)).sqrt();
        let elev = self.cfg.source_elevation;
        let max_lag = d / c * SAMPLE_RATE * elev.cos() + 0.5;
        self.gcc.cross(LEFT, RIGHT, &mut self.cross);
        let (lag, peak, second) = self.cross.peak(max_lag, self.cfg.refine, self.cfg.upsample);
        // t_L - t_R = -(d/c) sin(alpha) cos(elev) for the head-relative azimuth alpha.
        let s = (-lag * c / (d * SAMPLE_RATE) / elev.cos()).clamp(-1.0, 1.0);
        let alpha = s.asin();
        let front = wrap_angle(self.head_yaw + alpha);
        let back = wrap_angle(self.head_yaw + PI - alpha);

        // Front or back: which candidate's predicted lags from each head microphone to the tail
        // agree better with the measured cross-correlations.
        let (mut score_f, mut score_b, mut separation) = (0.0, 0.0, 0.0f64);
        let pairs = [(LEFT, TAIL), (RIGHT, TAIL), (CENTRE, TAIL)];
        for &(a, b) in &pairs {
            self.gcc.cross(a, b, &mut self.cross);
            let lag_of = |az: f64| far_field_tdoa(pos[a], pos[b], direction(az, elev), c) * SAMPLE_RATE;
            let (tf, tb) = (lag_of(front), lag_of(back));
            separation = separation.max((tf - tb).abs());
            score_f += self.cross.grid_max(tf - 0.75, tf + 0.75, 0.25).1;
            score_b += self.cross.grid_max(tb - 0.75, tb + 0.75, 0.25).1;
        }
        let (score_f, score_b) = (score_f / pairs.len() as f64, score_b / pairs.len() as f64);
        let resolved =
            separation >= self.cfg.front_back_min_separation && (score_f - score_b).abs() >= self.cfg.front_back_margin;
        let azimuth = if resolved && score_b > score_f { back } else { front };

        let signal_share = (1.0 - p.background / pw.max(1e-30)).clamp(0.0, 1.0);
        let sharp = if peak > 0.0 { 1.0 - 0.5 * (second.max(0.0) / peak).min(1.0) } else { 0.0 };
        let confidence = peak.clamp(0.0, 1.0) * signal_share * sharp;
        if confidence < self.cfg.min_confidence {
            self.stats.low_confidence += 1;
            return;
        }
        self.stats.sounds += 1;
        out.push(Event::Sound(Sound {
            t: p.t,
            azimuth,
            azimuth_head: wrap_angle(azimuth - self.head_yaw),
            elevation: None,
            level,
            confidence,
            front_back_resolved: resolved,
            lag_samples: lag,
            snr_db: 10.0 * (pw / p.background.max(1e-30)).log10(),
            during_motion: p.during_motion,
        }));
    }
}

/// Mean square of the two ears at one sample, full scale 1.
fn power(l: i16, r: i16) -> f64 {
    let (a, b) = (l as f64 / 32768.0, r as f64 / 32768.0);
    0.5 * (a * a + b * b)
}
