//! Synthetic microphone blocks: what MiRo-E's four microphones would record from sound sources
//! in a free field, with background noise. Used by the tests, the direction table, the CLI's
//! `sound synth`, and the mock robot.
//!
//! Each source holds its signal at 20 kHz (unit RMS over its length) and a level (RMS in
//! counts at 1 m). Each microphone hears it delayed by distance / c (a windowed-sinc fractional
//! delay, exact to well under 1 % of a sample below 8 kHz) and scaled by 1/distance. The
//! background is independent Gaussian noise on every microphone. The robot's own motors
//! ([`MotorNoise`], told the speeds with [`Synth::set_motion`]) add one low-passed noise from a
//! point inside the body, the same signal on every microphone (delayed and scaled by distance),
//! at a level that rises with the wheel, turn and head-joint speeds and follows them with a
//! spin-up time constant. Randomness comes only from the seed given.

use std::f64::consts::{PI, TAU};
use std::sync::Arc;

use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

use crate::geometry::{dist, MicArray, Vec3, BLOCK_LEN, BLOCK_SAMPLES, CHANNELS, SAMPLE_RATE, SPEED_OF_SOUND};

/// Half the number of taps of the fractional-delay filter.
const HALF_TAPS: usize = 24;

#[derive(Debug, Clone, PartialEq)]
pub struct SynthConfig {
    /// RMS of the background noise on each microphone, counts (full scale 32768).
    pub noise_rms: f64,
    pub speed_of_sound: f64,
    pub mics: MicArray,
    /// Amplitude reflection coefficient of the floor (z = 0): each source also sounds from its
    /// mirror image below the floor, this much weaker (0: free field; a hard floor is near 1).
    pub floor_reflection: f64,
    /// The robot's own motor noise (silent until [`Synth::set_motion`] says something moves).
    pub motors: MotorNoise,
}

impl Default for SynthConfig {
    fn default() -> Self {
        SynthConfig {
            noise_rms: 100.0,
            speed_of_sound: SPEED_OF_SOUND,
            mics: MicArray::miro_e(),
            floor_reflection: 0.0,
            motors: MotorNoise::default(),
        }
    }
}

/// The robot's own motors as the microphones hear them: RMS at the left ear, counts, per unit of
/// speed of each kind of motion (the three add as independent noises), reached with a first-order
/// lag of `time_constant` (the motors spin up and down), from a point `source` in the body frame.
/// ASSUMPTION: MiRo-E's motor noise is not measured in the reference; the defaults make full
/// wheel speed (0.4 m/s) about 1200 counts RMS (-29 dBFS) and keep motion below the hearing node's
/// default "moving" thresholds (0.01 m/s, 0.05 rad/s, 0.1 rad/s) at or under 30 counts, half the
/// mock's background noise.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MotorNoise {
    /// Counts RMS per m/s of forward speed.
    pub wheels: f64,
    /// Counts RMS per rad/s of body turn.
    pub turn: f64,
    /// Counts RMS per rad/s of the fastest head joint (lift, yaw, pitch).
    pub joints: f64,
    /// Seconds the level takes to follow a change of speed (63 %).
    pub time_constant: f64,
    /// Low-pass corner of the noise, Hz (the motors and gears whine low).
    pub corner_hz: f64,
    /// Where the noise comes from, body frame (m): the drive motors, low in the body.
    pub source: Vec3,
}

impl Default for MotorNoise {
    fn default() -> Self {
        MotorNoise {
            wheels: 3000.0,
            turn: 600.0,
            joints: 300.0,
            time_constant: 0.08,
            corner_hz: 1500.0,
            source: [0.0, 0.0, 0.05],
        }
    }
}

impl MotorNoise {
    /// The problem with these values, if any (`key.field: why`).
    pub fn check(&self, key: &str) -> Result<(), String> {
        for (f, v, hi) in [("wheels", self.wheels, 1e5), ("turn", self.turn, 1e5), ("joints", self.joints, 1e5)] {
            if !(v.is_finite() && (0.0..=hi).contains(&v)) {
                return Err(format!("{key}.{f}: {v} must be within 0 .. {hi} counts per unit of speed"));
            }
        }
        if !(self.time_constant.is_finite() && self.time_constant > 0.0 && self.time_constant <= 10.0) {
            return Err(format!("{key}.time_constant: {} must be within (0, 10] s", self.time_constant));
        }
        if !(self.corner_hz.is_finite() && self.corner_hz >= 10.0 && self.corner_hz <= 9000.0) {
            return Err(format!("{key}.corner_hz: {} must be within 10 .. 9000 Hz", self.corner_hz));
        }
        if self.source.iter().any(|v| !v.is_finite() || v.abs() > 1.0) {
            return Err(format!("{key}.source: {:?} must be within 1 m of the body origin", self.source));
        }
        Ok(())
    }

    /// The level the motors settle at for `motion`, counts RMS at the left ear.
    pub fn level(&self, motion: &Motion) -> f64 {
        let parts =
            [self.wheels * motion.linear.abs(), self.turn * motion.angular.abs(), self.joints * motion.joints.abs()];
        let l = parts.iter().map(|p| p * p).sum::<f64>().sqrt();
        if l.is_finite() {
            l
        } else {
            0.0
        }
    }
}

/// How fast the robot moves: forward m/s, turn rad/s, the fastest head joint rad/s.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Motion {
    pub linear: f64,
    pub angular: f64,
    pub joints: f64,
}

/// The motor noise's running state: its level, filter and the last samples (for the delays).
struct MotorState {
    rng: Xoshiro256PlusPlus,
    motion: Motion,
    level: f64,
    lowpass: f64,
    history: [f64; MOTOR_HISTORY],
    written: usize,
}

/// Samples of motor noise kept for the delays to the microphones (the farthest is well under
/// 0.5 m away, 30 samples).
const MOTOR_HISTORY: usize = 64;

/// Where the robot is: world x, y (m), heading theta (rad, REP 103), and its head's yaw (rad).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RobotPose {
    pub x: f64,
    pub y: f64,
    pub theta: f64,
    pub head_yaw: f64,
}

impl RobotPose {
    /// A body-frame point in world coordinates.
    pub fn to_world(&self, p: Vec3) -> Vec3 {
        let (s, c) = self.theta.sin_cos();
        [self.x + c * p[0] - s * p[1], self.y + s * p[0] + c * p[1], p[2]]
    }

    /// The world point at `azimuth` (rad, body frame) and horizontal `distance` (m) from the
    /// body origin, `height` m above the floor.
    pub fn point_at(&self, azimuth: f64, distance: f64, height: f64) -> Vec3 {
        self.to_world([distance * azimuth.cos(), distance * azimuth.sin(), height])
    }
}

/// A sound source at a world position.
#[derive(Debug, Clone, PartialEq)]
pub struct Source {
    pub position: Vec3,
    /// When its first sample sounds (at the source), seconds on the synth's clock.
    pub start: f64,
    /// RMS at 1 m, counts.
    pub level: f64,
    signal: Arc<Vec<f32>>,
}

impl Source {
    /// `samples` at 20 kHz, rescaled to unit RMS (RMS over the whole clip, silences included).
    pub fn from_samples(position: Vec3, start: f64, level: f64, samples: &[f32]) -> Self {
        let rms = (samples.iter().map(|&x| (x as f64).powi(2)).sum::<f64>() / samples.len().max(1) as f64).sqrt();
        let k = if rms > 0.0 { 1.0 / rms } else { 0.0 };
        Source { position, start, level, signal: Arc::new(samples.iter().map(|&x| (x as f64 * k) as f32).collect()) }
    }

    /// A burst of white noise with 5 ms raised-cosine ramps.
    pub fn noise_burst(position: Vec3, start: f64, duration: f64, level: f64, seed: u64) -> Self {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let n = (duration * SAMPLE_RATE).round().max(1.0) as usize;
        let x: Vec<f32> = (0..n).map(|i| (gaussian(&mut rng) * ramp(i, n, 100)) as f32).collect();
        Source::from_samples(position, start, level, &x)
    }

    /// A voice-like tone: fundamental `f0` Hz with harmonics up to 4 kHz falling as 1/k, a
    /// 5.5 Hz vibrato of +-3 %, 10 ms ramps.
    pub fn voice(position: Vec3, start: f64, duration: f64, level: f64, f0: f64) -> Self {
        let n = (duration * SAMPLE_RATE).round().max(1.0) as usize;
        let harmonics = ((4000.0 / f0).floor() as usize).max(1);
        let mut phase = 0.0;
        let x: Vec<f32> = (0..n)
            .map(|i| {
                let t = i as f64 / SAMPLE_RATE;
                let f = f0 * (1.0 + 0.03 * (TAU * 5.5 * t).sin());
                phase += TAU * f / SAMPLE_RATE;
                let v: f64 = (1..=harmonics).map(|k| (k as f64 * phase + 0.7 * k as f64).sin() / k as f64).sum();
                (v * ramp(i, n, 200)) as f32
            })
            .collect();
        Source::from_samples(position, start, level, &x)
    }

    /// Duration of the signal, seconds.
    pub fn duration(&self) -> f64 {
        self.signal.len() as f64 / SAMPLE_RATE
    }

    /// The signal value at fractional sample index `x` (windowed-sinc interpolation; 0 outside).
    fn sample_at(&self, base: i64, taps: &[f64; 2 * HALF_TAPS]) -> f64 {
        let s = &self.signal;
        let mut acc = 0.0;
        for (j, &w) in taps.iter().enumerate() {
            let idx = base + j as i64 - HALF_TAPS as i64 + 1;
            if idx >= 0 && (idx as usize) < s.len() {
                acc += w * s[idx as usize] as f64;
            }
        }
        acc
    }
}

/// The signal level (counts RMS at 1 m) that gives `snr_db` at `distance` m over `noise_rms`.
pub fn level_for_snr(snr_db: f64, noise_rms: f64, distance: f64) -> f64 {
    noise_rms * 10f64.powf(snr_db / 20.0) * distance
}

/// Makes blocks, one after another, on its own clock (block k covers [k, k+1) x 25 ms).
pub struct Synth {
    cfg: SynthConfig,
    rng: Xoshiro256PlusPlus,
    next: u64,
    motor: MotorState,
}

impl Synth {
    pub fn new(cfg: SynthConfig, seed: u64) -> Self {
        let motor = MotorState {
            rng: Xoshiro256PlusPlus::seed_from_u64(seed ^ 0x6d6f_746f_7273),
            motion: Motion::default(),
            level: 0.0,
            lowpass: 0.0,
            history: [0.0; MOTOR_HISTORY],
            written: 0,
        };
        Synth { cfg, rng: Xoshiro256PlusPlus::seed_from_u64(seed), next: 0, motor }
    }

    /// How fast the robot moves from the next block on (its motors' noise follows).
    pub fn set_motion(&mut self, motion: Motion) {
        self.motor.motion = motion;
    }

    /// The motor noise's level now, counts RMS at the left ear.
    pub fn motor_level(&self) -> f64 {
        self.motor.level
    }

    /// Start time of the next block, seconds.
    pub fn time(&self) -> f64 {
        self.next as f64 / SAMPLE_RATE
    }

    /// End time of the last block made (the `now` to hand the hearing with it).
    pub fn now(&self) -> f64 {
        self.time()
    }

    /// The next block (channel-major L, R, C, T) for the robot at `pose` (held for the block).
    pub fn block(&mut self, sources: &[Source], pose: &RobotPose) -> [i16; BLOCK_LEN] {
        let mut out = [0.0f64; BLOCK_LEN];
        for v in out.iter_mut() {
            *v = self.cfg.noise_rms * gaussian(&mut self.rng);
        }
        let mics = self.cfg.mics.positions(pose.head_yaw).map(|p| pose.to_world(p));
        let t0 = self.next as i64;
        for src in sources {
            let first = (src.start * SAMPLE_RATE).floor() as i64;
            // 2000 samples of travel time: sources within 34 m are heard in full.
            let last = first + src.signal.len() as i64 + 2000;
            if t0 + (BLOCK_SAMPLES as i64) < first || t0 > last {
                continue;
            }
            let p = src.position;
            let images = [(p, 1.0), ([p[0], p[1], -p[2]], self.cfg.floor_reflection)];
            for (m, &(image, k)) in (0..CHANNELS).flat_map(|m| images.iter().map(move |im| (m, im))) {
                let mic = &mics[m];
                if k == 0.0 {
                    continue;
                }
                let r = dist(*mic, image).max(0.05);
                let gain = k * src.level / r;
                // Signal index heard at stream sample n: n - start*fs - r/c*fs.
                let offset = src.start * SAMPLE_RATE + r / self.cfg.speed_of_sound * SAMPLE_RATE;
                let base_f = (t0 as f64 - offset).floor();
                let frac = (t0 as f64 - offset) - base_f;
                let taps = sinc_taps(frac);
                let base = base_f as i64;
                for i in 0..BLOCK_SAMPLES {
                    out[m * BLOCK_SAMPLES + i] += gain * src.sample_at(base + i as i64, &taps);
                }
            }
        }
        self.add_motors(&mut out, pose.head_yaw);
        self.next += BLOCK_SAMPLES as u64;
        out.map(|v| v.round().clamp(i16::MIN as f64, i16::MAX as f64) as i16)
    }

    /// The motors' noise, one signal heard on every microphone from inside the body.
    fn add_motors(&mut self, out: &mut [f64; BLOCK_LEN], head_yaw: f64) {
        let cfg = self.cfg.motors;
        let m = &mut self.motor;
        let target = cfg.level(&m.motion);
        if target == 0.0 && m.level < 1e-3 {
            m.level = 0.0;
            return; // silent: draws nothing, so a still robot's audio is as without motors
        }
        let mics = self.cfg.mics.positions(head_yaw);
        let d: [f64; CHANNELS] = std::array::from_fn(|c| dist(mics[c], cfg.source).max(0.02));
        let nearest = d.iter().cloned().fold(f64::INFINITY, f64::min);
        let delay: [usize; CHANNELS] = std::array::from_fn(|c| {
            (((d[c] - nearest) / self.cfg.speed_of_sound * SAMPLE_RATE).round() as usize).min(MOTOR_HISTORY - 1)
        });
        let gain: [f64; CHANNELS] = std::array::from_fn(|c| d[0] / d[c]);
        let follow = 1.0 - (-1.0 / (cfg.time_constant * SAMPLE_RATE)).exp();
        let a = (-TAU * cfg.corner_hz / SAMPLE_RATE).exp();
        let unit = ((1.0 + a) / (1.0 - a)).sqrt(); // the one-pole filter's output back to unit RMS
        for i in 0..BLOCK_SAMPLES {
            m.level += follow * (target - m.level);
            m.lowpass = a * m.lowpass + (1.0 - a) * gaussian(&mut m.rng);
            m.history[m.written % MOTOR_HISTORY] = m.level * unit * m.lowpass;
            for c in 0..CHANNELS {
                let k = (m.written + MOTOR_HISTORY - delay[c]) % MOTOR_HISTORY;
                out[c * BLOCK_SAMPLES + i] += gain[c] * m.history[k];
            }
            m.written += 1;
        }
    }
}

/// Taps `w[j]` so that `sum_j w[j] s[base + j - H + 1]` is `s(base + frac)`.
fn sinc_taps(frac: f64) -> [f64; 2 * HALF_TAPS] {
    let mut w = [0.0; 2 * HALF_TAPS];
    for (j, v) in w.iter_mut().enumerate() {
        let x = j as f64 - HALF_TAPS as f64 + 1.0 - frac; // tap position relative to the point
        let sinc = if x.abs() < 1e-12 { 1.0 } else { (PI * x).sin() / (PI * x) };
        // Blackman window over [-H, H].
        let u = (x + HALF_TAPS as f64) / (2.0 * HALF_TAPS as f64);
        let win = 0.42 - 0.5 * (TAU * u).cos() + 0.08 * (2.0 * TAU * u).cos();
        *v = sinc * win;
    }
    w
}

fn ramp(i: usize, n: usize, len: usize) -> f64 {
    let d = i.min(n - 1 - i);
    if d >= len {
        1.0
    } else {
        0.5 - 0.5 * (PI * d as f64 / len as f64).cos()
    }
}

/// A standard normal variate (Box-Muller).
pub fn gaussian<R: Rng + ?Sized>(rng: &mut R) -> f64 {
    let u1: f64 = rng.gen::<f64>().max(1e-300);
    let u2: f64 = rng.gen();
    (-2.0 * u1.ln()).sqrt() * (TAU * u2).cos()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{LEFT, RIGHT};

    #[test]
    fn noise_has_the_asked_rms_and_is_seeded() {
        let cfg = SynthConfig { noise_rms: 200.0, ..SynthConfig::default() };
        let mut a = Synth::new(cfg.clone(), 7);
        let mut b = Synth::new(cfg, 7);
        let pose = RobotPose::default();
        let x = a.block(&[], &pose);
        assert_eq!(x, b.block(&[], &pose));
        let rms = (x.iter().map(|&v| (v as f64).powi(2)).sum::<f64>() / x.len() as f64).sqrt();
        assert!((rms - 200.0).abs() < 15.0, "{rms}");
        assert!((a.time() - 0.025).abs() < 1e-12);
    }

    #[test]
    fn a_source_on_the_left_is_louder_and_earlier_on_the_left() {
        let cfg = SynthConfig { noise_rms: 0.0, ..SynthConfig::default() };
        let mut s = Synth::new(cfg, 1);
        let pose = RobotPose::default();
        let src = Source::noise_burst(pose.point_at(PI / 2.0, 0.3, 0.26), 0.0, 0.1, 3000.0, 3);
        let x = s.block(&[src], &pose);
        let e =
            |c: usize| x[c * BLOCK_SAMPLES..(c + 1) * BLOCK_SAMPLES].iter().map(|&v| (v as f64).powi(2)).sum::<f64>();
        assert!(e(LEFT) > 1.2 * e(RIGHT), "{} {}", e(LEFT), e(RIGHT));
        // The first sample the left ear hears comes before the right ear's.
        let first = |c: usize| x[c * BLOCK_SAMPLES..(c + 1) * BLOCK_SAMPLES].iter().position(|&v| v.abs() > 50);
        assert!(first(LEFT) < first(RIGHT), "{:?} {:?}", first(LEFT), first(RIGHT));
    }

    fn rms(x: &[i16]) -> f64 {
        (x.iter().map(|&v| (v as f64).powi(2)).sum::<f64>() / x.len() as f64).sqrt()
    }

    #[test]
    fn motor_noise_rises_with_speed_is_correlated_and_silent_when_still() {
        let cfg = SynthConfig { noise_rms: 0.0, ..SynthConfig::default() };
        let mut s = Synth::new(cfg.clone(), 2);
        let pose = RobotPose::default();
        assert!(s.block(&[], &pose).iter().all(|&v| v == 0), "a still robot makes no motor noise");
        let mut level_at = |v: f64| {
            s.set_motion(Motion { linear: v, ..Motion::default() });
            for _ in 0..20 {
                s.block(&[], &pose); // half a second: the level has settled
            }
            let x = s.block(&[], &pose);
            (rms(&x[LEFT * BLOCK_SAMPLES..(LEFT + 1) * BLOCK_SAMPLES]), x)
        };
        let (slow, _) = level_at(0.05);
        let (fast, x) = level_at(0.3);
        let want = cfg.motors.wheels * 0.3;
        assert!((fast - want).abs() < 0.15 * want, "{fast} vs {want}");
        assert!(fast > 4.0 * slow, "{fast} {slow}");
        // One source inside the body: the ears' signals are nearly the same (correlation > 0.9).
        let (l, r) = (&x[LEFT * BLOCK_SAMPLES..][..BLOCK_SAMPLES], &x[RIGHT * BLOCK_SAMPLES..][..BLOCK_SAMPLES]);
        let dot = |a: &[i16], b: &[i16]| a.iter().zip(b).map(|(&p, &q)| p as f64 * q as f64).sum::<f64>();
        let corr = dot(l, r) / (dot(l, l) * dot(r, r)).sqrt();
        assert!(corr > 0.9, "{corr}");
        // Stopping: the level falls away with the time constant.
        let mut s2 = Synth::new(cfg, 2);
        s2.set_motion(Motion { angular: 1.0, ..Motion::default() });
        for _ in 0..20 {
            s2.block(&[], &pose);
        }
        s2.set_motion(Motion::default());
        for _ in 0..20 {
            s2.block(&[], &pose);
        }
        assert!(s2.motor_level() < 0.01 * 600.0, "{}", s2.motor_level());
    }

    #[test]
    fn motor_noise_config_is_checked() {
        assert!(MotorNoise::default().check("m").is_ok());
        let bad = MotorNoise { time_constant: 0.0, ..MotorNoise::default() };
        assert!(bad.check("m").unwrap_err().contains("m.time_constant"));
        assert!(MotorNoise { wheels: f64::NAN, ..MotorNoise::default() }.check("m").is_err());
        assert!(MotorNoise { source: [2.0, 0.0, 0.0], ..MotorNoise::default() }.check("m").is_err());
    }

    #[test]
    fn the_fractional_delay_is_accurate() {
        // A 1 kHz sine delayed by 0.3 samples through the taps against the exact value.
        let s: Vec<f32> = (0..200).map(|i| (TAU * 1000.0 * i as f64 / SAMPLE_RATE).sin() as f32).collect();
        let src = Source { position: [0.0; 3], start: 0.0, level: 1.0, signal: Arc::new(s) };
        let taps = sinc_taps(0.3);
        let got = src.sample_at(100, &taps);
        let want = (TAU * 1000.0 * 100.3 / SAMPLE_RATE).sin();
        assert!((got - want).abs() < 1e-3, "{got} {want}");
    }
}
