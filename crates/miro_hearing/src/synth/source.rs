//! Sound sources ([`Source`]): a signal at 20 kHz (unit RMS over its length), a level (RMS in
//! counts at 1 m) and a position, heard at each microphone delayed by distance / c (a
//! windowed-sinc fractional delay, exact to well under 1 % of a sample below 8 kHz) and scaled
//! by 1/distance, with an optional mirror image below the floor.

use std::f64::consts::{PI, TAU};
use std::sync::Arc;

use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

use super::gaussian;
use crate::geometry::{dist, Vec3, BLOCK_LEN, BLOCK_SAMPLES, CHANNELS, SAMPLE_RATE};

/// Half the number of taps of the fractional-delay filter.
const HALF_TAPS: usize = 24;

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

    /// Adds what microphones `mics` (world frame) hear of this source during the block that
    /// starts at stream sample `t0`; the floor's mirror image sounds `floor_reflection` as loud.
    pub(super) fn add_to(
        &self,
        out: &mut [f64; BLOCK_LEN],
        mics: &[Vec3; CHANNELS],
        t0: i64,
        floor_reflection: f64,
        speed_of_sound: f64,
    ) {
        let first = (self.start * SAMPLE_RATE).floor() as i64;
        // 2000 samples of travel time: sources within 34 m are heard in full.
        let last = first + self.signal.len() as i64 + 2000;
        if t0 + (BLOCK_SAMPLES as i64) < first || t0 > last {
            return;
        }
        let p = self.position;
        let images = [(p, 1.0), ([p[0], p[1], -p[2]], floor_reflection)];
        for (m, &(image, k)) in (0..CHANNELS).flat_map(|m| images.iter().map(move |im| (m, im))) {
            let mic = &mics[m];
            if k == 0.0 {
                continue;
            }
            let r = dist(*mic, image).max(0.05);
            let gain = k * self.level / r;
            // Signal index heard at stream sample n: n - start*fs - r/c*fs.
            let offset = self.start * SAMPLE_RATE + r / speed_of_sound * SAMPLE_RATE;
            let base_f = (t0 as f64 - offset).floor();
            let frac = (t0 as f64 - offset) - base_f;
            let taps = sinc_taps(frac);
            let base = base_f as i64;
            for i in 0..BLOCK_SAMPLES {
                out[m * BLOCK_SAMPLES + i] += gain * self.sample_at(base + i as i64, &taps);
            }
        }
    }
}

/// The signal level (counts RMS at 1 m) that gives `snr_db` at `distance` m over `noise_rms`.
pub fn level_for_snr(snr_db: f64, noise_rms: f64, distance: f64) -> f64 {
    noise_rms * 10f64.powf(snr_db / 20.0) * distance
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

#[cfg(test)]
mod tests {
    use super::*;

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
