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

/// The seed of robot `robot`'s controller generator in a run (or a real swarm's run) with seed
/// `seed`: `derive_seed(seed, 1000 + robot)`. The simulator, the lockstep server and the robot
/// binary all use this one convention, so a robot draws the same in each.
pub fn robot_seed(seed: u64, robot: u64) -> u64 {
    derive_seed(seed, 1000 + robot)
}

/// The seed of sub-stream `stream` of `seed`: `splitmix64(seed ^ splitmix64(stream))`.
///
/// This is the documented derivation used for run seeds (`derive_seed(S, i)` is run i of an
/// evaluation with seed S), robot seeds within a run, and design seeds within an experiment.
pub fn derive_seed(seed: u64, stream: u64) -> u64 {
    splitmix64(seed ^ splitmix64(stream))
}

/// SplitMix64's golden gamma: the step between the states it mixes.
pub const GOLDEN_GAMMA: u64 = 0x9E37_79B9_7F4A_7C15;

/// One round of the SplitMix64 output function on `x + golden gamma`.
fn splitmix64(x: u64) -> u64 {
    mix64(x.wrapping_add(GOLDEN_GAMMA))
}

/// SplitMix64's output mix of the state `z`: a bijection of 64-bit words whose every output
/// bit depends on every input bit (the simulator's counter-based noise reads it too).
#[inline(always)]
pub fn mix64(mut z: u64) -> u64 {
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

    /// Two uniforms in [0, 1) with 32 random bits each, from one 64-bit draw (sensor noise,
    /// where 32 bits are plenty and draws are the hot path).
    fn uniform_pair(&mut self) -> (f64, f64) {
        let x = self.next_u64();
        let scale = 1.0 / (1u64 << 32) as f64;
        ((x >> 32) as f64 * scale, (x & 0xFFFF_FFFF) as f64 * scale)
    }

    /// `N` uniforms in [lo, hi) with 32 random bits each, two per 64-bit draw.
    fn uniforms_in<const N: usize>(&mut self, lo: f64, hi: f64) -> [f64; N] {
        let mut out = [0.0; N];
        for pair in out.chunks_mut(2) {
            let (a, b) = self.uniform_pair();
            pair[0] = lo + (hi - lo) * a;
            if let Some(second) = pair.get_mut(1) {
                *second = lo + (hi - lo) * b;
            }
        }
        out
    }

    /// Uniform in [lo, hi).
    fn uniform_in(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }

    /// Uniform integer in [0, n): ⌊uniform()·n⌋ (bias below 2⁻⁵³ n, one draw). `n = 0` gives 0.
    fn below(&mut self, n: u32) -> u32 {
        if n == 0 {
            return 0;
        }
        // The product can round up to n for u just below 1.
        ((self.uniform() * f64::from(n)) as u32).min(n - 1)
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

    /// Two independent standard normal samples (Marsaglia's polar method: no trigonometry).
    fn standard_normal_pair(&mut self) -> (f64, f64) {
        loop {
            let u = 2.0 * self.uniform() - 1.0;
            let v = 2.0 * self.uniform() - 1.0;
            let s = u * u + v * v;
            if s > 0.0 && s < 1.0 {
                let f = (-2.0 * s.ln() / s).sqrt();
                return (u * f, v * f);
            }
        }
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
    fn uniform_arrays_stay_in_range() {
        let mut g = generator(7);
        let xs: [f64; 3] = g.uniforms_in(-0.5, 0.5);
        assert!(xs.iter().all(|x| (-0.5..0.5).contains(x)));
        let many: Vec<f64> = (0..5000).flat_map(|_| g.uniforms_in::<8>(0.0, 1.0)).collect();
        let mean = many.iter().sum::<f64>() / many.len() as f64;
        assert!((mean - 0.5).abs() < 0.01, "{mean}");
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
    fn normal_pairs_are_uncorrelated_with_unit_variance() {
        let mut g = generator(6);
        let pairs: Vec<(f64, f64)> = (0..20_000).map(|_| g.standard_normal_pair()).collect();
        let n = pairs.len() as f64;
        let var_a = pairs.iter().map(|p| p.0 * p.0).sum::<f64>() / n;
        let var_b = pairs.iter().map(|p| p.1 * p.1).sum::<f64>() / n;
        let cov = pairs.iter().map(|p| p.0 * p.1).sum::<f64>() / n;
        assert!((var_a - 1.0).abs() < 0.05 && (var_b - 1.0).abs() < 0.05 && cov.abs() < 0.03, "{var_a} {var_b} {cov}");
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

/// A generator that replays given uniforms, for tests that script each random draw.
///
/// Each draw consumes the next scripted value u: `uniform()` returns u (to 53 bits) and
/// `below(n)` returns ⌊u·n⌋. It panics when the script runs out, so a test also checks
/// that a module draws exactly as often as it should.
#[derive(Debug, Clone)]
pub struct Scripted {
    values: std::collections::VecDeque<f64>,
}

impl Scripted {
    /// A generator that yields `uniforms` (each in [0, 1)) and then panics.
    pub fn new(uniforms: &[f64]) -> Scripted {
        assert!(uniforms.iter().all(|u| (0.0..1.0).contains(u)), "scripted uniforms must be in [0, 1)");
        Scripted { values: uniforms.iter().copied().collect() }
    }

    /// A generator that panics on any draw.
    pub fn none() -> Scripted {
        Scripted::new(&[])
    }

    /// Draws not yet made.
    pub fn remaining(&self) -> usize {
        self.values.len()
    }

    fn next_word(&mut self) -> u64 {
        let u = self.values.pop_front().expect("scripted generator exhausted: an unexpected random draw");
        ((u * (1u64 << 53) as f64) as u64) << 11
    }
}

impl rand_core::TryRng for Scripted {
    type Error = std::convert::Infallible;

    fn try_next_u32(&mut self) -> Result<u32, Self::Error> {
        Ok((self.next_word() >> 32) as u32)
    }

    fn try_next_u64(&mut self) -> Result<u64, Self::Error> {
        Ok(self.next_word())
    }

    fn try_fill_bytes(&mut self, dst: &mut [u8]) -> Result<(), Self::Error> {
        for chunk in dst.chunks_mut(8) {
            let word = self.next_word().to_le_bytes();
            chunk.copy_from_slice(&word[..chunk.len()]);
        }
        Ok(())
    }
}

#[cfg(test)]
mod scripted_tests {
    use super::*;

    #[test]
    fn scripted_draws_replay_the_script() {
        let mut s = Scripted::new(&[0.25, 0.5, 0.999, 0.0]);
        assert_eq!(s.uniform(), 0.25);
        assert_eq!(s.below(7), 3);
        assert_eq!(s.below(7), 6);
        assert_eq!(s.below(7), 0);
        assert_eq!(s.remaining(), 0);
    }

    #[test]
    #[should_panic(expected = "unexpected random draw")]
    fn an_unscripted_draw_panics() {
        Scripted::none().uniform();
    }
}
