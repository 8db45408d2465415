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

mod motor_noise;
mod source;

use std::f64::consts::TAU;

use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

use crate::geometry::{MicArray, Vec3, BLOCK_LEN, BLOCK_SAMPLES, SAMPLE_RATE, SPEED_OF_SOUND};
use motor_noise::MotorVoice;
pub use motor_noise::{Motion, MotorNoise};
pub use source::{level_for_snr, Source};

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

/// Makes blocks, one after another, on its own clock (block k covers [k, k+1) x 25 ms).
pub struct Synth {
    cfg: SynthConfig,
    rng: Xoshiro256PlusPlus,
    next: u64,
    motor: MotorVoice,
}

impl Synth {
    pub fn new(cfg: SynthConfig, seed: u64) -> Self {
        Synth { cfg, rng: Xoshiro256PlusPlus::seed_from_u64(seed), next: 0, motor: MotorVoice::new(seed) }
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
            src.add_to(&mut out, &mics, t0, self.cfg.floor_reflection, self.cfg.speed_of_sound);
        }
        self.motor.add(&self.cfg.motors, self.cfg.mics.positions(pose.head_yaw), self.cfg.speed_of_sound, &mut out);
        self.next += BLOCK_SAMPLES as u64;
        out.map(|v| v.round().clamp(i16::MIN as f64, i16::MAX as f64) as i16)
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
    use std::f64::consts::PI;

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
}
