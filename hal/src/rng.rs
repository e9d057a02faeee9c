//! Seeded randomness: the one generator every random draw in gianduja comes from.
//!
//! Nothing calls an unseeded source. A run is a pure function of its seed: the caller builds a
//! [`Generator`] from a seed and passes it down. Sub-streams (one per robot, per run, ...) get
//! their seeds from [`derive_seed`], so adding a stream never shifts the others and the result
//! does not depend on how work is split over threads or processes.
//!
//! The sampling helpers of [`Draw`] are our own (a few lines each) rather than a library's, so a
//! dependency update can never change a score obtained with a given seed.

use rand_core::SeedableRng;

pub use rand_core::Rng;

/// The generator used everywhere: xoshiro256++ (fast, 256-bit state, good statistical quality).
pub type Generator = rand_xoshiro::Xoshiro256PlusPlus;

/// A generator whose whole stream is fixed by `seed`.
pub fn generator(seed: u64) -> Generator {
    Generator::seed_from_u64(seed)
}

/// The seed of sub-stream `stream` of `seed`: `splitmix64(seed ^ splitmix64(stream))`.
///
/// This is the documented derivation used for run seeds (`derive_seed(S, i)` is run i of an
/// evaluation with seed S), robot seeds within a run, and design seeds within an experiment.
pub fn derive_seed(seed: u64, stream: u64) -> u64 {
    splitmix64(seed ^ splitmix64(stream))
}

/// One round of the SplitMix64 output function on `x + golden gamma`.
fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The draws controllers and simulators need, on any generator.
pub trait Draw: Rng {
    /// Uniform in [0, 1), with 53 random bits.
    fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in [lo, hi).
    fn uniform_in(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }

    /// Uniform integer in [0, n), without modulo bias (Lemire's method). `n = 0` gives 0.
    fn below(&mut self, n: u32) -> u32 {
        if n == 0 {
            return 0;
        }
        let threshold = n.wrapping_neg() % n;
        loop {
            let m = u64::from(self.next_u32()) * u64::from(n);
            if (m as u32) >= threshold {
                return (m >> 32) as u32;
            }
        }
    }

    /// True with probability `p` (`uniform() < p`, as ARGoS's `Bernoulli`).
    fn bernoulli(&mut self, p: f64) -> bool {
        self.uniform() < p
    }

    /// Standard normal sample (Box–Muller, one of the pair).
    fn standard_normal(&mut self) -> f64 {
        // 1 - uniform() is in (0, 1], so the logarithm is finite.
        let r = (-2.0 * (1.0 - self.uniform()).ln()).sqrt();
        r * (std::f64::consts::TAU * self.uniform()).cos()
    }

    /// Shuffles `items` uniformly in place (Fisher–Yates).
    fn shuffle<T>(&mut self, items: &mut [T]) {
        for i in (1..items.len()).rev() {
            let j = self.below(i as u32 + 1) as usize;
            items.swap(i, j);
        }
    }
}

impl<R: Rng + ?Sized> Draw for R {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_same_stream_and_streams_differ() {
        let a: Vec<u64> = (0..4).map(|_| 0).scan(generator(9), |g, _| Some(g.next_u64())).collect();
        let b: Vec<u64> = (0..4).map(|_| 0).scan(generator(9), |g, _| Some(g.next_u64())).collect();
        assert_eq!(a, b);
        assert_ne!(derive_seed(9, 0), derive_seed(9, 1));
        assert_ne!(derive_seed(9, 0), derive_seed(10, 0));
    }

    #[test]
    fn below_stays_in_range_and_covers_it() {
        let mut g = generator(1);
        let mut seen = [0u32; 7];
        for _ in 0..7000 {
            seen[g.below(7) as usize] += 1;
        }
        assert!(seen.iter().all(|&c| c > 800), "{seen:?}");
        assert_eq!(g.below(1), 0);
        assert_eq!(g.below(0), 0);
    }

    #[test]
    fn uniform_is_in_the_unit_interval_with_the_right_mean() {
        let mut g = generator(2);
        let xs: Vec<f64> = (0..10_000).map(|_| g.uniform()).collect();
        assert!(xs.iter().all(|&x| (0.0..1.0).contains(&x)));
        let mean = xs.iter().sum::<f64>() / xs.len() as f64;
        assert!((mean - 0.5).abs() < 0.02, "{mean}");
    }

    #[test]
    fn bernoulli_extremes_are_certain() {
        let mut g = generator(3);
        assert!((0..100).all(|_| g.bernoulli(1.0)));
        assert!((0..100).all(|_| !g.bernoulli(0.0)));
    }

    #[test]
    fn normal_has_unit_variance() {
        let mut g = generator(4);
        let xs: Vec<f64> = (0..20_000).map(|_| g.standard_normal()).collect();
        let mean = xs.iter().sum::<f64>() / xs.len() as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / xs.len() as f64;
        assert!(mean.abs() < 0.03 && (var - 1.0).abs() < 0.05, "{mean} {var}");
    }

    #[test]
    fn shuffle_is_a_permutation() {
        let mut g = generator(5);
        let mut v: Vec<u32> = (0..10).collect();
        g.shuffle(&mut v);
        let mut sorted = v.clone();
        sorted.sort();
        assert_eq!(sorted, (0..10).collect::<Vec<_>>());
    }
}
