//! Counter-based noise: every random number the world draws while it runs is a pure function of
//! (the run's noise seed, what it is for, the step, the robots involved, its index).
//!
//! Nothing is drawn in sequence from a stream, so which sensors a step simulates, and in which
//! order, cannot change any value: a robot whose controller reads only its ground sensors this
//! step gets exactly the ground readings it would get with every sensor simulated, and a robot
//! process in the lockstep loop (which is sent every reading) sees exactly what the in-process
//! evaluation computes. It also lets a step draw the noise of all robots at once, lane by lane.
//!
//! The generator: per step and kind, a 64-bit key from [`hal::rng::derive_seed`]; per value, the
//! SplitMix64 output function at the position given by a counter that packs the robot, the
//! other body and the index: splitmix64(key + counter·γ), a stream that can be read at any
//! position. Each 64-bit value gives two uniforms of 24 bits (f32 resolution).

use std::f32::consts::FRAC_1_SQRT_2;

use hal::rng::derive_seed;

use wide::{f32x8, u32x8};

use crate::fastmath::{ln_f32, sin_cos_quarter};

/// What a draw is for. Each kind has its own keys, so kinds never share values.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Kind {
    /// Wheel speed noise, two normals per robot.
    Wheels = 1,
    /// Proximity noise, one uniform per sensor.
    Proximity = 2,
    /// Light noise, one uniform per sensor.
    Light = 3,
    /// Ground noise, one uniform per sensor.
    Ground = 4,
    /// Packet loss, one uniform per (receiver, sender).
    Loss = 5,
    /// Range-and-bearing noise and bearing offsets, a few per (receiver, sender).
    Packet = 6,
    /// The order senders are heard in when a packet budget applies, per receiver.
    Order = 7,
}

/// The key of one kind of draw at one step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct StepKey(u64);

/// The noise of one run.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Noise {
    seed: u64,
}

/// The counter of the `index`-th 64-bit value drawn by `robot` about `other` (the sender of a
/// packet, or 0). Bodies are below 256 (missions have at most 200 robots, plus the beacon),
/// indices below 16.
#[inline(always)]
pub(crate) fn counter(robot: usize, other: usize, index: usize) -> u32 {
    debug_assert!(robot < 256 && other < 256 && index < 16);
    ((robot as u32) << 12) | ((other as u32) << 4) | index as u32
}

impl StepKey {
    /// The 64 random bits at `counter`.
    #[inline(always)]
    pub(crate) fn bits(self, counter: u32) -> u64 {
        hal::rng::mix64(self.0.wrapping_add(u64::from(counter).wrapping_mul(hal::rng::GOLDEN_GAMMA)))
    }

    /// Two uniforms in [0, 1), 24 random bits each, from the value at `counter`.
    #[inline(always)]
    pub(crate) fn uniform_pair(self, counter: u32) -> (f32, f32) {
        let b = self.bits(counter);
        (to_unit((b >> 32) as u32), to_unit(b as u32))
    }

    /// `N` uniforms in [−level, level), from values `first`, `first + 1`, ... (two each).
    #[inline(always)]
    pub(crate) fn symmetric<const N: usize>(self, first: u32, level: f32) -> [f32; N] {
        let mut out = [0.0; N];
        for (k, pair) in out.chunks_mut(2).enumerate() {
            let (a, b) = self.uniform_pair(first + k as u32);
            pair[0] = level * (2.0 * a - 1.0);
            if let Some(second) = pair.get_mut(1) {
                *second = level * (2.0 * b - 1.0);
            }
        }
        out
    }

    /// [`symmetric`](Self::symmetric) for 8 values, computed in lanes: the same values, in the
    /// same order.
    #[inline(always)]
    pub(crate) fn symmetric_lanes(self, first: u32, level: f32) -> f32x8 {
        // A pair's first uniform comes from the high half of its word: swap the halves, so that
        // the words' 32-bit fields, low to high, are the values in order.
        let words: [u64; 4] = std::array::from_fn(|k| self.bits(first + k as u32).rotate_left(32));
        let bits = u32x8::new(thirty_two_bit_lanes(words)) >> 8;
        // Below 2²⁴, so the signed conversion is exact, as `to_unit`'s.
        let unit = f32x8::from_i32x8(bytemuck::cast(bits)) * f32x8::splat(1.0 / 16_777_216.0);
        f32x8::splat(level) * (f32x8::splat(2.0) * unit - f32x8::splat(1.0))
    }

    /// Two independent standard normals (Box–Muller) from the value at `counter`. The radius
    /// comes from a uniform in [2⁻²⁴, 1], so |z| ≤ 5.8 ([`NORMAL_MOST`]): tails beyond that (a
    /// probability of 7·10⁻⁹) are cut.
    #[inline(always)]
    pub(crate) fn normal_pair(self, counter: u32) -> (f32, f32) {
        let b = self.bits(counter);
        let u = 1.0 - to_unit((b >> 32) as u32);
        let r = (-2.0 * ln_f32(u)).sqrt();
        let (s, c) = uniform_angle(b as u32);
        (r * c, r * s)
    }
}

/// No normal of [`StepKey::normal_pair`] is larger than this in magnitude (the largest radius,
/// √(−2 ln 2⁻²⁴) = 5.77, with room for the polynomial logarithm's error).
pub(crate) const NORMAL_MOST: f64 = 5.8;

/// The eight 16-bit fields of two words, low to high: the first word's four, then the second's.
#[inline(always)]
pub(crate) fn sixteen_bit_lanes(words: [u64; 2]) -> [i16; 8] {
    if cfg!(target_endian = "little") {
        // The words' bytes in memory are those fields in order: one load, no shifts.
        bytemuck::cast(words)
    } else {
        std::array::from_fn(|k| (words[k / 4] >> (16 * (k % 4))) as i16)
    }
}

/// The eight 32-bit fields of four words, low to high, as [`sixteen_bit_lanes`].
#[inline(always)]
fn thirty_two_bit_lanes(words: [u64; 4]) -> [u32; 8] {
    if cfg!(target_endian = "little") {
        bytemuck::cast(words)
    } else {
        std::array::from_fn(|k| (words[k / 2] >> (32 * (k % 2))) as u32)
    }
}

/// A uniform in [0, 1) from the top 24 bits of `bits`.
#[inline(always)]
pub(crate) fn to_unit(bits: u32) -> f32 {
    (bits >> 8) as f32 * (1.0 / 16_777_216.0)
}

/// (sin θ, cos θ) of an angle uniform in [0, 2π), from 32 random bits: the top two choose the
/// quadrant, the next 22 the angle within it.
#[inline(always)]
fn uniform_angle(bits: u32) -> (f32, f32) {
    let quadrant = bits >> 30;
    // r in [−π/4, π/4): the angle within the quadrant, less π/4.
    let f = ((bits >> 8) & 0x3f_ffff) as f32 * (1.0 / 4_194_304.0);
    let (sr, cr) = sin_cos_quarter((f - 0.5) * std::f32::consts::FRAC_PI_2);
    // Rotate by π/4, then by the quadrant.
    let (s, c) = ((sr + cr) * FRAC_1_SQRT_2, (cr - sr) * FRAC_1_SQRT_2);
    // Quadrants 0 to 3: (s, c), (c, −s), (−s, −c), (−c, s), without branches (so that a loop
    // over robots vectorizes).
    let swap = quadrant & 1 == 1;
    let (first, second) = if swap { (c, s) } else { (s, c) };
    let first_sign = if quadrant >> 1 == 1 { -1.0 } else { 1.0 };
    let second_sign = if ((quadrant + 1) >> 1) & 1 == 1 { -1.0 } else { 1.0 };
    (first * first_sign, second * second_sign)
}

/// N(0, σ) truncated to ±`limit`, from one uniform `u` in [0, 1), by the inverse of the
/// normal's distribution function: one draw, never a loop, whatever the truncation. A σ or a
/// limit that is not positive gives 0.
pub(crate) fn truncated_normal(u: f64, sigma: f64, limit: f64) -> f64 {
    if !(sigma > 0.0 && limit > 0.0) {
        return 0.0;
    }
    let high = normal_cdf(limit / sigma);
    let low = 1.0 - high;
    let p = low + u * (high - low);
    (sigma * inverse_normal_cdf(p)).clamp(-limit, limit)
}

/// Φ(x), through erfc (Numerical Recipes' Chebyshev fit, relative error below 1.2e-7).
fn normal_cdf(x: f64) -> f64 {
    let z = x.abs() / std::f64::consts::SQRT_2;
    let t = 1.0 / (1.0 + 0.5 * z);
    let poly = -z * z - 1.265_512_23
        + t * (1.000_023_68
            + t * (0.374_091_96
                + t * (0.096_784_18
                    + t * (-0.186_288_06
                        + t * (0.278_868_07
                            + t * (-1.135_203_98 + t * (1.488_515_87 + t * (-0.822_152_23 + t * 0.170_872_77))))))));
    let erfc = t * poly.exp();
    if x >= 0.0 { 1.0 - 0.5 * erfc } else { 0.5 * erfc }
}

/// Φ⁻¹(p) for p in (0, 1) (P. J. Acklam's rational approximation, relative error below 1.2e-9);
/// ±∞ at 0 and 1.
fn inverse_normal_cdf(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969_683_028_665_376e1,
        2.209_460_984_245_205e2,
        -2.759_285_104_469_687e2,
        1.383_577_518_672_69e2,
        -3.066_479_806_614_716e1,
        2.506_628_277_459_239,
    ];
    const B: [f64; 5] = [
        -5.447_609_879_822_406e1,
        1.615_858_368_580_409e2,
        -1.556_989_798_598_866e2,
        6.680_131_188_771_972e1,
        -1.328_068_155_288_572e1,
    ];
    const C: [f64; 6] = [
        -7.784_894_002_430_293e-3,
        -3.223_964_580_411_365e-1,
        -2.400_758_277_161_838,
        -2.549_732_539_343_734,
        4.374_664_141_464_968,
        2.938_163_982_698_783,
    ];
    const D: [f64; 4] =
        [7.784_695_709_041_462e-3, 3.224_671_290_700_398e-1, 2.445_134_137_142_996, 3.754_408_661_907_416];
    if p <= 0.0 {
        return f64::NEG_INFINITY;
    }
    if p >= 1.0 {
        return f64::INFINITY;
    }
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    if p < 0.02425 {
        tail((-2.0 * p.ln()).sqrt())
    } else if p > 1.0 - 0.02425 {
        -tail((-2.0 * (1.0 - p).ln()).sqrt())
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    }
}

impl Noise {
    /// The noise of the run whose noise seed is `seed`.
    pub(crate) fn new(seed: u64) -> Noise {
        Noise { seed }
    }

    /// The key of `kind` at `step`.
    #[inline]
    pub(crate) fn key(&self, kind: Kind, step: u32) -> StepKey {
        StepKey(derive_seed(self.seed, ((kind as u64) << 32) | u64::from(step)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn words_split_into_their_fields_low_to_high() {
        let words = [0x0123_4567_89ab_cdef_u64, 0xfedc_ba98_7654_3210];
        let sixteen = [0xcdef_u16, 0x89ab, 0x4567, 0x0123, 0x3210, 0x7654, 0xba98, 0xfedc].map(|v| v as i16);
        assert_eq!(sixteen_bit_lanes(words), sixteen);
        let four = [words[0], words[1], 1, u64::MAX];
        assert_eq!(
            thirty_two_bit_lanes(four),
            [0x89ab_cdef, 0x0123_4567, 0x7654_3210, 0xfedc_ba98, 1, 0, u32::MAX, u32::MAX]
        );
    }

    #[test]
    fn symmetric_values_in_lanes_are_the_scalar_ones() {
        for first in [0, 17, 4096 * 3 + 5] {
            for level in [0.0, 0.05, 1.0] {
                let lanes = key().symmetric_lanes(first, level);
                assert_eq!(lanes.to_array(), key().symmetric::<8>(first, level), "first {first}, level {level}");
            }
        }
    }

    fn key() -> StepKey {
        Noise::new(42).key(Kind::Proximity, 7)
    }

    #[test]
    fn uniforms_are_uniform_and_independent_of_their_neighbours() {
        let k = key();
        let n = 200_000u32;
        let xs: Vec<f32> = (0..n / 2).flat_map(|c| <[f32; 2]>::from(k.uniform_pair(c))).collect();
        assert!(xs.iter().all(|x| (0.0..1.0).contains(x)));
        let mean = xs.iter().map(|&x| f64::from(x)).sum::<f64>() / f64::from(n);
        assert!((mean - 0.5).abs() < 0.003, "{mean}");
        // Deciles within 3% of n/10.
        let mut bins = [0u32; 10];
        xs.iter().for_each(|&x| bins[(x * 10.0) as usize] += 1);
        assert!(bins.iter().all(|&b| (f64::from(b) - f64::from(n) / 10.0).abs() < 600.0), "{bins:?}");
        // Neighbouring counters (the next sensor, the next robot) are uncorrelated.
        for lag in [1usize, 16, 4096] {
            let cov =
                xs.iter().zip(&xs[lag..]).map(|(&a, &b)| (f64::from(a) - 0.5) * (f64::from(b) - 0.5)).sum::<f64>()
                    / (xs.len() - lag) as f64;
            assert!((cov * 12.0).abs() < 0.01, "lag {lag}: correlation {}", cov * 12.0);
        }
    }

    #[test]
    fn steps_and_kinds_draw_different_values() {
        let noise = Noise::new(42);
        let a = noise.key(Kind::Proximity, 7);
        assert_ne!(a, noise.key(Kind::Proximity, 8));
        assert_ne!(a, noise.key(Kind::Light, 7));
        assert_ne!(a, Noise::new(43).key(Kind::Proximity, 7));
        assert_eq!(a, noise.key(Kind::Proximity, 7));
        // The same counter in two steps: uncorrelated.
        let b = noise.key(Kind::Proximity, 8);
        let pairs: Vec<(f64, f64)> =
            (0..50_000).map(|c| (f64::from(a.uniform_pair(c).0), f64::from(b.uniform_pair(c).0))).collect();
        let cov = pairs.iter().map(|(x, y)| (x - 0.5) * (y - 0.5)).sum::<f64>() / pairs.len() as f64;
        assert!((cov * 12.0).abs() < 0.02, "{}", cov * 12.0);
    }

    #[test]
    fn no_normal_is_beyond_its_bound() {
        // The smallest uniform the radius is drawn from, 2⁻²⁴, gives the largest radius.
        let largest = (-2.0 * crate::fastmath::ln_f32(1.0 - to_unit(u32::MAX))).sqrt();
        assert!(f64::from(largest) > 5.7 && f64::from(largest) <= NORMAL_MOST, "{largest}");
    }

    #[test]
    fn normal_pairs_have_unit_variance_and_no_correlation() {
        let k = Noise::new(5).key(Kind::Wheels, 1);
        let pairs: Vec<(f64, f64)> = (0..100_000u32)
            .map(|c| {
                let (a, b) = k.normal_pair(c);
                (f64::from(a), f64::from(b))
            })
            .collect();
        let n = pairs.len() as f64;
        let mean = pairs.iter().map(|p| p.0 + p.1).sum::<f64>() / (2.0 * n);
        let var_a = pairs.iter().map(|p| p.0 * p.0).sum::<f64>() / n;
        let var_b = pairs.iter().map(|p| p.1 * p.1).sum::<f64>() / n;
        let cov = pairs.iter().map(|p| p.0 * p.1).sum::<f64>() / n;
        assert!(mean.abs() < 0.01, "{mean}");
        assert!((var_a - 1.0).abs() < 0.02 && (var_b - 1.0).abs() < 0.02 && cov.abs() < 0.01, "{var_a} {var_b} {cov}");
        // The share beyond 2σ is the normal's 4.55%.
        let beyond = pairs.iter().filter(|p| p.0.abs() > 2.0).count() as f64 / n;
        assert!((beyond - 0.0455).abs() < 0.003, "{beyond}");
    }

    #[test]
    fn truncated_normals_stay_within_the_limit_with_the_normals_shape() {
        let draws: Vec<f64> =
            (0..100_000u32).map(|c| truncated_normal(f64::from(key().uniform_pair(c).0), 10.0, 20.0)).collect();
        assert!(draws.iter().all(|x| x.abs() <= 20.0));
        // Within ±1σ: Φ(1) − Φ(−1) of the 95.45% kept, 71.5%.
        let inner = draws.iter().filter(|x| x.abs() < 10.0).count() as f64 / draws.len() as f64;
        assert!((inner - 0.6827 / 0.9545).abs() < 0.005, "{inner}");
        let mean = draws.iter().sum::<f64>() / draws.len() as f64;
        assert!(mean.abs() < 0.1, "{mean}");
        // Degenerate settings give no offset instead of a hang.
        assert_eq!(truncated_normal(0.3, 10.0, 0.0), 0.0);
        assert_eq!(truncated_normal(0.3, 0.0, 20.0), 0.0);
        assert!(truncated_normal(0.999_999, 1e-3, 20.0).abs() < 0.01);
        assert!((normal_cdf(1.0) - 0.841_344_746).abs() < 1e-7 && (normal_cdf(-2.0) - 0.022_750_132).abs() < 1e-8);
        assert!((inverse_normal_cdf(0.975) - 1.959_963_985).abs() < 1e-8);
    }

    #[test]
    fn uniform_angles_lie_on_the_unit_circle_and_cover_it() {
        let mut octants = [0u32; 8];
        for c in 0..80_000u32 {
            let (s, cs) = uniform_angle(key().bits(c) as u32);
            assert!((s * s + cs * cs - 1.0).abs() < 1e-6);
            let a = s.atan2(cs).rem_euclid(std::f32::consts::TAU);
            octants[((a / std::f32::consts::FRAC_PI_4) as usize).min(7)] += 1;
        }
        assert!(octants.iter().all(|&o| (9_500..10_500).contains(&o)), "{octants:?}");
    }
}
