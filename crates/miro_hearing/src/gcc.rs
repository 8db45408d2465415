//! Generalised cross-correlation with phase transform (GCC-PHAT) between microphone pairs,
//! evaluated at any fractional lag.
//!
//! For channels `a` and `b` with spectra `A`, `B`, the weighted cross-spectrum is
//! `Psi_k = A_k conj(B_k) / |A_k conj(B_k)|^beta` over the band's bins, and
//! `r(tau) = sum_k Re(Psi_k exp(i 2 pi k tau / N)) / sum_k |Psi_k|`, which lies in [-1, 1] and
//! peaks at `tau = t_a - t_b` in samples (positive when `a` hears the sound later). Evaluating
//! this sum directly on a fine grid is what an infinitely zero-padded inverse FFT would give, at
//! a cost that grows only with the number of lags looked at (a few dozen).

use std::f64::consts::TAU;
use std::sync::Arc;

use realfft::num_complex::Complex;
use realfft::{RealFftPlanner, RealToComplex};

use crate::geometry::{CHANNELS, SAMPLE_RATE};

/// The spectra of one analysis window on all four channels.
pub struct Gcc {
    n: usize,
    window: usize,
    fft: Arc<dyn RealToComplex<f32>>,
    input: Vec<f32>,
    scratch: Vec<Complex<f32>>,
    taper: Vec<f32>,
    spectra: [Vec<Complex<f32>>; CHANNELS],
    k_lo: usize,
    k_hi: usize,
    beta: f64,
}

/// The weighted cross-spectrum of one pair, ready to be evaluated at any lag.
#[derive(Debug, Clone, Default)]
pub struct CrossSpectrum {
    psi: Vec<Complex<f64>>,
    k_lo: usize,
    n: usize,
    norm: f64,
}

impl Gcc {
    /// `window` samples per channel, zero-padded to a power of two with room for the lags.
    pub fn new(window: usize, band_low_hz: f64, band_high_hz: f64, beta: f64) -> Self {
        let n = (window + 64).next_power_of_two();
        let mut planner = RealFftPlanner::<f32>::new();
        let fft = planner.plan_fft_forward(n);
        let scratch = fft.make_scratch_vec();
        let spectra = std::array::from_fn(|_| fft.make_output_vec());
        let bin = SAMPLE_RATE / n as f64;
        let k_lo = ((band_low_hz / bin).ceil() as usize).max(1);
        let k_hi = ((band_high_hz / bin).floor() as usize).min(n / 2 - 1).max(k_lo);
        // Tukey taper, 5 % each side: keeps the onset (the first, direct sound) at full weight.
        let edge = (window / 20).max(1);
        let taper = (0..window)
            .map(|i| {
                let d = i.min(window - 1 - i);
                if d >= edge {
                    1.0
                } else {
                    (0.5 - 0.5 * (std::f64::consts::PI * d as f64 / edge as f64).cos()) as f32
                }
            })
            .collect();
        Gcc { n, window, fft, input: vec![0.0; n], scratch, taper, spectra, k_lo, k_hi, beta }
    }

    /// FFT length.
    pub fn fft_len(&self) -> usize {
        self.n
    }

    /// Number of frequency bins in the band.
    pub fn band_bins(&self) -> usize {
        self.k_hi - self.k_lo + 1
    }

    /// Takes one window per channel (each exactly `window` samples) and computes the spectra.
    pub fn load(&mut self, channels: [&[f32]; CHANNELS]) {
        for (c, x) in channels.iter().enumerate() {
            assert_eq!(x.len(), self.window, "window length");
            let mean = x.iter().map(|&v| v as f64).sum::<f64>() / x.len() as f64;
            for (i, v) in self.input.iter_mut().enumerate() {
                *v = if i < self.window { (x[i] - mean as f32) * self.taper[i] } else { 0.0 };
            }
            // Lengths are the planner's own, so this cannot fail.
            self.fft.process_with_scratch(&mut self.input, &mut self.spectra[c], &mut self.scratch).expect("fft");
        }
    }

    /// The weighted cross-spectrum of channels `a` and `b` of the loaded window.
    pub fn cross(&self, a: usize, b: usize, out: &mut CrossSpectrum) {
        out.psi.clear();
        out.k_lo = self.k_lo;
        out.n = self.n;
        let mut norm = 0.0;
        for k in self.k_lo..=self.k_hi {
            let x = self.spectra[a][k];
            let y = self.spectra[b][k];
            let g = Complex::new(x.re as f64, x.im as f64) * Complex::new(y.re as f64, -y.im as f64);
            let m = g.norm();
            let scale = if m <= 1e-30 {
                0.0
            } else if self.beta == 0.5 {
                1.0 / m.sqrt()
            } else if self.beta == 1.0 {
                1.0 / m
            } else {
                m.powf(-self.beta)
            };
            let w = g * scale;
            norm += w.norm();
            out.psi.push(w);
        }
        out.norm = norm;
    }
}

impl CrossSpectrum {
    /// The normalised cross-correlation at lag `tau` samples (`t_a - t_b`), in [-1, 1].
    pub fn at(&self, tau: f64) -> f64 {
        if self.norm <= 0.0 {
            return 0.0;
        }
        // exp(i w k) by recurrence, in four interleaved lanes so the multiplications pipeline.
        let w = TAU * tau / self.n as f64;
        let rot = |k: f64| {
            let (s, c) = (w * k).sin_cos();
            Complex::new(c, s)
        };
        let k0 = self.k_lo as f64;
        let mut z = [rot(k0), rot(k0 + 1.0), rot(k0 + 2.0), rot(k0 + 3.0)];
        let step = rot(4.0);
        let mut sum = [0.0; 4];
        let mut chunks = self.psi.chunks_exact(4);
        for c in &mut chunks {
            for l in 0..4 {
                sum[l] += c[l].re * z[l].re - c[l].im * z[l].im;
                z[l] *= step;
            }
        }
        for (l, p) in chunks.remainder().iter().enumerate() {
            sum[l] += p.re * z[l].re - p.im * z[l].im;
        }
        (sum[0] + sum[1] + sum[2] + sum[3]) / self.norm
    }

    /// The highest value on a grid of `step` over `[lo, hi]`: (lag, value).
    pub fn grid_max(&self, lo: f64, hi: f64, step: f64) -> (f64, f64) {
        let n = ((hi - lo) / step).round().max(0.0) as usize;
        let mut best = (lo, f64::NEG_INFINITY);
        for i in 0..=n {
            let tau = lo + i as f64 * step;
            let v = self.at(tau);
            if v > best.1 {
                best = (tau, v);
            }
        }
        best
    }

    /// The peak within `[-max_lag, max_lag]`, refined below one sample: (lag, value, second),
    /// where `second` is the highest other local maximum at least one sample away (or 0).
    pub fn peak(&self, max_lag: f64, refine: crate::config::Refine, upsample: u32) -> (f64, f64, f64) {
        use crate::config::Refine;
        // Half a sample is fine enough to land in the main lobe (about 3 samples wide at 7 kHz).
        let coarse_step = match refine {
            Refine::Parabolic => 1.0,
            Refine::Upsampled => 0.5,
        };
        let lim = match refine {
            Refine::Parabolic => max_lag.ceil(),
            Refine::Upsampled => (max_lag / coarse_step).ceil() * coarse_step,
        };
        let n = (2.0 * lim / coarse_step).round() as usize;
        let values: Vec<f64> = (0..=n).map(|i| self.at(-lim + i as f64 * coarse_step)).collect();
        let mut i_best = 0;
        for i in 1..values.len() {
            if values[i] > values[i_best] {
                i_best = i;
            }
        }
        // Second local maximum at least one sample from the best.
        let mut second: f64 = 0.0;
        for i in 0..values.len() {
            let left = if i == 0 { f64::NEG_INFINITY } else { values[i - 1] };
            let right = values.get(i + 1).copied().unwrap_or(f64::NEG_INFINITY);
            let far = ((i as f64 - i_best as f64) * coarse_step).abs() >= 1.0;
            if far && values[i] >= left && values[i] >= right {
                second = second.max(values[i]);
            }
        }
        let tau0 = -lim + i_best as f64 * coarse_step;
        let (tau, value) = match refine {
            Refine::Parabolic => {
                let y0 = if i_best > 0 { values[i_best - 1] } else { self.at(tau0 - 1.0) };
                let y2 = values.get(i_best + 1).copied().unwrap_or_else(|| self.at(tau0 + 1.0));
                let d = parabola(y0, values[i_best], y2);
                let t = tau0 + d;
                (t, self.at(t))
            }
            Refine::Upsampled => {
                let step = 1.0 / upsample.max(1) as f64;
                let (t1, v1) = self.grid_max(tau0 - coarse_step, tau0 + coarse_step, step);
                let d = parabola(self.at(t1 - step), v1, self.at(t1 + step)) * step;
                let t = t1 + d;
                let v = self.at(t);
                if v >= v1 {
                    (t, v)
                } else {
                    (t1, v1)
                }
            }
        };
        (tau.clamp(-max_lag, max_lag), value, second)
    }
}

/// Offset in (-0.5, 0.5) of a parabola's vertex through (-1, y0), (0, y1), (1, y2).
fn parabola(y0: f64, y1: f64, y2: f64) -> f64 {
    let den = y0 - 2.0 * y1 + y2;
    if den >= 0.0 || !den.is_finite() {
        return 0.0;
    }
    (0.5 * (y0 - y2) / den).clamp(-0.5, 0.5)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Refine;
    use rand::{Rng, SeedableRng};

    /// White noise, and a copy delayed by `delay` samples (exactly, through the spectrum).
    fn pair(delay: f64, len: usize, seed: u64) -> (Vec<f32>, Vec<f32>) {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed);
        let n = 2 * len;
        let x: Vec<f64> = (0..n).map(|_| rng.gen::<f64>() - 0.5).collect();
        // Delay by a phase ramp (circular; the window is taken from the middle).
        let mut planner = realfft::RealFftPlanner::<f64>::new();
        let f = planner.plan_fft_forward(n);
        let inv = planner.plan_fft_inverse(n);
        let mut input = x.clone();
        let mut spec = f.make_output_vec();
        f.process(&mut input, &mut spec).unwrap();
        for (k, s) in spec.iter_mut().enumerate() {
            let ph = -TAU * k as f64 * delay / n as f64;
            *s *= Complex::new(ph.cos(), ph.sin());
        }
        let last = spec.len() - 1;
        spec[0].im = 0.0;
        spec[last].im = 0.0;
        let mut y = vec![0.0; n];
        inv.process(&mut spec, &mut y).unwrap();
        let a: Vec<f32> = y[len / 2..len / 2 + len].iter().map(|v| (v / n as f64) as f32).collect();
        let b: Vec<f32> = x[len / 2..len / 2 + len].iter().map(|&v| v as f32).collect();
        (a, b)
    }

    #[test]
    fn finds_a_known_fractional_delay() {
        for (i, &d) in [-5.7, -2.25, 0.0, 0.4, 3.3, 6.0].iter().enumerate() {
            let (a, b) = pair(d, 1024, i as u64);
            let mut g = Gcc::new(1024, 200.0, 7000.0, 1.0);
            g.load([&a, &b, &b, &b]);
            let mut cs = CrossSpectrum::default();
            g.cross(0, 1, &mut cs);
            let (tau, v, _) = cs.peak(6.6, Refine::Upsampled, 16);
            assert!((tau - d).abs() < 0.05, "delay {d}: found {tau}");
            assert!(v > 0.8, "coherent copy: peak {v}");
            let (tau_p, _, _) = cs.peak(6.6, Refine::Parabolic, 1);
            assert!((tau_p - d).abs() < 0.3, "parabolic, delay {d}: found {tau_p}");
        }
    }

    #[test]
    fn unrelated_noise_has_a_low_peak() {
        let (a, _) = pair(0.0, 1024, 1);
        let (b, _) = pair(0.0, 1024, 2);
        let mut g = Gcc::new(1024, 200.0, 7000.0, 1.0);
        g.load([&a, &b, &a, &b]);
        let mut cs = CrossSpectrum::default();
        g.cross(0, 1, &mut cs);
        let (_, v, _) = cs.peak(6.6, Refine::Upsampled, 16);
        assert!(v < 0.2, "{v}");
    }
}
