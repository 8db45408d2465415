//! The robot's own motors as the microphones hear them ([`MotorNoise`]): one low-passed noise
//! from a point inside the body, the same signal on every microphone (delayed and scaled by
//! distance), at a level that rises with the wheel, turn and head-joint speeds ([`Motion`]) and
//! follows them with a spin-up time constant.

use std::f64::consts::TAU;

use miro_rl_core::config::{check_range, join, ConfigError, Validate};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

use super::gaussian;
use crate::geometry::{dist, Vec3, BLOCK_LEN, BLOCK_SAMPLES, CHANNELS, SAMPLE_RATE};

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

impl Validate for MotorNoise {
    fn validate(&self, prefix: &str) -> Result<(), ConfigError> {
        check_range(prefix, "wheels", self.wheels, 0.0, 1e5, false)?;
        check_range(prefix, "turn", self.turn, 0.0, 1e5, false)?;
        check_range(prefix, "joints", self.joints, 0.0, 1e5, false)?;
        check_range(prefix, "time_constant", self.time_constant, 0.0, 10.0, true)?;
        check_range(prefix, "corner_hz", self.corner_hz, 10.0, 9000.0, false)?;
        for (i, v) in self.source.iter().enumerate() {
            check_range(&join(prefix, "source"), &i.to_string(), *v, -1.0, 1.0, false)?;
        }
        Ok(())
    }
}

impl MotorNoise {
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
pub(super) struct MotorVoice {
    rng: Xoshiro256PlusPlus,
    pub(super) motion: Motion,
    pub(super) level: f64,
    lowpass: f64,
    history: [f64; MOTOR_HISTORY],
    written: usize,
}

/// Samples of motor noise kept for the delays to the microphones (the farthest is well under
/// 0.5 m away, 30 samples).
const MOTOR_HISTORY: usize = 64;

impl MotorVoice {
    pub(super) fn new(seed: u64) -> Self {
        MotorVoice {
            rng: Xoshiro256PlusPlus::seed_from_u64(seed ^ 0x6d6f_746f_7273),
            motion: Motion::default(),
            level: 0.0,
            lowpass: 0.0,
            history: [0.0; MOTOR_HISTORY],
            written: 0,
        }
    }

    /// Adds a block of the motors' noise to `out`, heard at microphones `mics` (body frame).
    pub(super) fn add(
        &mut self,
        cfg: &MotorNoise,
        mics: [Vec3; CHANNELS],
        speed_of_sound: f64,
        out: &mut [f64; BLOCK_LEN],
    ) {
        let m = self;
        let target = cfg.level(&m.motion);
        if target == 0.0 && m.level < 1e-3 {
            m.level = 0.0;
            return; // silent: draws nothing, so a still robot's audio is as without motors
        }
        let d: [f64; CHANNELS] = std::array::from_fn(|c| dist(mics[c], cfg.source).max(0.02));
        let nearest = d.iter().cloned().fold(f64::INFINITY, f64::min);
        let delay: [usize; CHANNELS] = std::array::from_fn(|c| {
            (((d[c] - nearest) / speed_of_sound * SAMPLE_RATE).round() as usize).min(MOTOR_HISTORY - 1)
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

#[cfg(test)]
mod tests {
    use super::super::{RobotPose, Synth, SynthConfig};
    use super::*;
    use crate::geometry::{LEFT, RIGHT};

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
        MotorNoise::default().validate("m").unwrap();
        let bad = MotorNoise { time_constant: 0.0, ..MotorNoise::default() };
        assert_eq!(bad.validate("m").unwrap_err().key, "m.time_constant");
        assert_eq!(MotorNoise { wheels: f64::NAN, ..MotorNoise::default() }.validate("m").unwrap_err().key, "m.wheels");
        let far = MotorNoise { source: [2.0, 0.0, 0.0], ..MotorNoise::default() };
        assert_eq!(far.validate("m").unwrap_err().key, "m.source.0");
    }
}
