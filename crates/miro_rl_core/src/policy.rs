//! Action selection: epsilon-greedy with per-episode decay, and softmax (Boltzmann) with a temperature.

use rand::Rng;

use crate::qtable::argmax;

/// Epsilon-greedy selection (paper Sec. 3): a uniformly random action with probability epsilon,
/// else the greedy one. Epsilon is multiplied by `decay` at the end of every episode.
#[derive(Debug, Clone, PartialEq)]
pub struct EpsilonGreedy {
    pub epsilon: f64,
    pub decay: f64,
}

impl EpsilonGreedy {
    #[inline]
    pub fn choose<R: Rng + ?Sized>(&self, q: &[f64], rng: &mut R) -> usize {
        if rng.gen::<f64>() < self.epsilon {
            rng.gen_range(0..q.len())
        } else {
            argmax(q)
        }
    }

    pub fn end_episode(&mut self) {
        self.epsilon *= self.decay;
    }
}

/// Softmax probabilities `pi(a) = exp((Q(a) - max Q) / tau) / sum_b exp((Q(b) - max Q) / tau)`.
///
/// The paper's Eq. 2 subtracts the maximum in the numerator only, which is not a distribution
/// and overflows for large Q / small tau; this is the normalised, numerically stable form. The
/// greedy action's term is exactly 1, so the sum lies in [1, n] and never overflows or vanishes.
/// `tau` must be positive and finite (the configuration validates it).
pub fn softmax_into(q: &[f64], tau: f64, out: &mut [f64]) {
    debug_assert_eq!(q.len(), out.len());
    debug_assert!(tau > 0.0 && tau.is_finite());
    let max = q.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let mut sum = 0.0;
    for (p, v) in out.iter_mut().zip(q) {
        *p = ((v - max) / tau).exp();
        sum += *p;
    }
    for p in out.iter_mut() {
        *p /= sum;
    }
}

pub fn softmax(q: &[f64], tau: f64) -> Vec<f64> {
    let mut out = vec![0.0; q.len()];
    softmax_into(q, tau, &mut out);
    out
}

/// Draws an index from a probability vector that sums to 1 (up to rounding).
pub fn sample<R: Rng + ?Sized>(probabilities: &[f64], rng: &mut R) -> usize {
    let u: f64 = rng.gen();
    let mut acc = 0.0;
    let mut last_possible = 0;
    for (i, p) in probabilities.iter().enumerate() {
        if *p > 0.0 {
            last_possible = i;
            acc += p;
            if u < acc {
                return i;
            }
        }
    }
    // Rounding left the cumulative sum a hair below u: the last action with any mass.
    last_possible
}

/// Softmax (Boltzmann) selection with a temperature that a discount multiplies down
/// (in the engagement level, on every body pat), never below `min_temperature`.
#[derive(Debug, Clone, PartialEq)]
pub struct Softmax {
    pub temperature: f64,
    pub discount: f64,
    pub min_temperature: f64,
}

impl Softmax {
    pub fn probabilities(&self, q: &[f64]) -> Vec<f64> {
        softmax(q, self.temperature)
    }

    pub fn choose<R: Rng + ?Sized>(&self, q: &[f64], rng: &mut R) -> usize {
        let mut p = [0.0; 8];
        if q.len() <= p.len() {
            let p = &mut p[..q.len()];
            softmax_into(q, self.temperature, p);
            sample(p, rng)
        } else {
            sample(&self.probabilities(q), rng)
        }
    }

    /// Multiplies the temperature by its discount, never going below the floor.
    pub fn discount(&mut self) {
        self.temperature = (self.temperature * self.discount).max(self.min_temperature);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use rand::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

    fn log_sum_exp(q: &[f64], tau: f64) -> f64 {
        let max = q.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        q.iter().map(|v| ((v - max) / tau).exp()).sum::<f64>().ln()
    }

    #[test]
    fn extreme_values_neither_overflow_nor_underflow() {
        for tau in [1e-3, 1e-2, 1.0, 100.0] {
            for q in [vec![1e6, -1e6, 0.0], vec![-1e6, -1e6, -1e6], vec![1e6, 1e6, 1e6], vec![1e6, 1e6 - 1e-3, -1e6]] {
                let p = softmax(&q, tau);
                assert!(p.iter().all(|x| x.is_finite() && *x >= 0.0), "{q:?} {tau} -> {p:?}");
                assert!((p.iter().sum::<f64>() - 1.0).abs() < 1e-12, "{q:?} {tau} -> {p:?}");
            }
        }
        let p = softmax(&[1e6, -1e6, 1e6], 1e-3);
        assert_eq!(p, vec![0.5, 0.0, 0.5]);
    }

    #[test]
    fn equal_values_are_uniform() {
        let p = softmax(&[3.0, 3.0, 3.0], 1e-3);
        for x in p {
            assert!((x - 1.0 / 3.0).abs() < 1e-15);
        }
    }

    #[test]
    fn temperature_floor_holds() {
        let mut s = Softmax { temperature: 1.0, discount: 0.1, min_temperature: 0.05 };
        s.discount();
        assert!((s.temperature - 0.1).abs() < 1e-15);
        s.discount();
        assert_eq!(s.temperature, 0.05);
    }

    #[test]
    fn sampling_matches_probabilities() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
        let p = [0.2, 0.5, 0.3];
        let mut counts = [0usize; 3];
        let n = 100_000;
        for _ in 0..n {
            counts[sample(&p, &mut rng)] += 1;
        }
        for (c, p) in counts.iter().zip(p) {
            assert!((*c as f64 / n as f64 - p).abs() < 0.01, "{counts:?}");
        }
        // An action of probability 0 is never drawn.
        for _ in 0..10_000 {
            assert_ne!(sample(&[0.5, 0.0, 0.5], &mut rng), 1);
        }
    }

    #[test]
    fn epsilon_greedy_explores_at_its_rate() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
        let mut eg = EpsilonGreedy { epsilon: 0.3, decay: 0.5 };
        let q = [0.0, 1.0];
        let n = 100_000;
        let non_greedy = (0..n).filter(|_| eg.choose(&q, &mut rng) == 0).count();
        // Half the random picks land on the greedy action: 0.15 expected.
        assert!((non_greedy as f64 / n as f64 - 0.15).abs() < 0.01);
        eg.end_episode();
        assert_eq!(eg.epsilon, 0.15);
    }

    proptest! {
        // proptest's default case count, from a fixed seed (no failure files).
        #![proptest_config(miro_testkit::proptest_config(256, 0x6d69_726f_5f70_6f01))]

        #[test]
        fn softmax_is_a_distribution(
            q in proptest::collection::vec(-1e6f64..1e6, 1..6),
            tau in 1e-3f64..1e3,
        ) {
            let p = softmax(&q, tau);
            let sum: f64 = p.iter().sum();
            prop_assert!((sum - 1.0).abs() < 1e-12, "sum {}", sum);
            let lse = log_sum_exp(&q, tau);
            let max = q.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            for (pi, qi) in p.iter().zip(&q) {
                prop_assert!(pi.is_finite() && *pi >= 0.0 && *pi <= 1.0);
                // Wherever the exact probability is representable as a normal f64, it is non-zero.
                let log_p = (qi - max) / tau - lse;
                if log_p > -700.0 {
                    prop_assert!(*pi > 0.0, "log p {} gave 0", log_p);
                }
            }
            // The greedy action has the largest probability.
            let g = argmax(&q);
            prop_assert!(p.iter().all(|x| *x <= p[g]));
        }

        #[test]
        fn softmax_is_shift_invariant(
            q in proptest::collection::vec(-1e3f64..1e3, 1..6),
            shift in -1e3f64..1e3,
            tau in 1e-1f64..1e3,
        ) {
            let shifted: Vec<f64> = q.iter().map(|v| v + shift).collect();
            for (a, b) in softmax(&q, tau).iter().zip(softmax(&shifted, tau)) {
                prop_assert!((a - b).abs() < 1e-9);
            }
        }

        #[test]
        fn higher_q_never_less_likely(
            q in proptest::collection::vec(-1e4f64..1e4, 2..6),
            tau in 1e-2f64..1e3,
        ) {
            let p = softmax(&q, tau);
            for i in 0..q.len() {
                for j in 0..q.len() {
                    if q[i] > q[j] {
                        prop_assert!(p[i] >= p[j]);
                    }
                }
            }
        }
    }
}
