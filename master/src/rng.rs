//! Portable random numbers for the genetic algorithm. The generator is ChaCha8 from
//! `rand_chacha`; the samplers are written here (uniform from the top 53 bits, unbiased
//! integers by rejection, normals by the Marsaglia polar method with `libm`'s logarithm) so
//! that a seed gives the same run on every platform and with every dependency version.
//!
//! Every generation draws from its own stream of the run's seed, so the random state of a
//! checkpoint is just (seed, generation).

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::Rng;

/// The generator of a run's generation `generation` (stream `generation` of `seed`).
pub fn generation_rng(seed: u64, generation: u32) -> GaRng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(u64::from(generation));
    GaRng { rng, spare: None }
}

/// The random numbers of one generation.
pub struct GaRng {
    rng: ChaCha8Rng,
    spare: Option<f64>,
}

impl GaRng {
    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        (self.rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform integer in [0, n) (n > 0), without modulo bias.
    pub fn below(&mut self, n: u64) -> u64 {
        assert!(n > 0, "below(0)");
        let zone = u64::MAX - (u64::MAX % n + 1) % n;
        loop {
            let x = self.rng.next_u64();
            if x <= zone {
                return x % n;
            }
        }
    }

    /// Standard normal deviate (Marsaglia polar method).
    pub fn normal(&mut self) -> f64 {
        if let Some(z) = self.spare.take() {
            return z;
        }
        loop {
            let u = 2.0 * self.uniform() - 1.0;
            let v = 2.0 * self.uniform() - 1.0;
            let s = u * u + v * v;
            if s > 0.0 && s < 1.0 {
                let factor = libm::sqrt(-2.0 * libm::log(s) / s);
                self.spare = Some(v * factor);
                return u * factor;
            }
        }
    }

    /// A uniformly random permutation of 0..n (Fisher-Yates).
    pub fn permutation(&mut self, n: usize) -> Vec<usize> {
        let mut p: Vec<usize> = (0..n).collect();
        for i in (1..n).rev() {
            let j = self.below(i as u64 + 1) as usize;
            p.swap(i, j);
        }
        p
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_are_reproducible_and_distinct() {
        let a: Vec<f64> = (0..5).map(|_| generation_rng(7, 3).uniform()).collect();
        assert!(a.windows(2).all(|w| w[0] == w[1]));
        let mut g3 = generation_rng(7, 3);
        let mut g4 = generation_rng(7, 4);
        assert_ne!(g3.uniform(), g4.uniform());
    }

    #[test]
    fn known_first_values_pin_the_generator() {
        // Pins the whole chain (ChaCha8 stream, seeding, samplers): if a dependency update
        // changed it, seeded runs would no longer reproduce their earlier results.
        let mut rng = generation_rng(42, 5);
        let values = [rng.uniform(), rng.normal(), rng.below(1000) as f64];
        assert_eq!(values, PINNED, "{values:?}");
    }

    const PINNED: [f64; 3] = [0.3527329318569201, 2.231527055574932, 876.0];

    #[test]
    fn normal_moments() {
        let mut rng = generation_rng(1, 1);
        let n = 200_000;
        let xs: Vec<f64> = (0..n).map(|_| rng.normal()).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        assert!(mean.abs() < 0.01, "mean {mean}");
        assert!((var - 1.0).abs() < 0.01, "variance {var}");
    }

    #[test]
    fn below_is_in_range_and_uniform() {
        let mut rng = generation_rng(2, 0);
        let mut counts = [0usize; 7];
        for _ in 0..70_000 {
            counts[rng.below(7) as usize] += 1;
        }
        assert!(
            counts.iter().all(|&c| (9_500..10_500).contains(&c)),
            "{counts:?}"
        );
    }

    #[test]
    fn permutation_is_a_permutation() {
        let mut rng = generation_rng(3, 0);
        let mut p = rng.permutation(100);
        p.sort_unstable();
        assert_eq!(p, (0..100).collect::<Vec<_>>());
    }
}
