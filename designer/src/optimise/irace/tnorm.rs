//! The truncated normal sampler irace uses (Robert 1995, via R's msm package).

use hal::rng::Draw;

/// A draw from N(mean, sd²) truncated to [lo, hi].
pub fn sample<R: Draw + ?Sized>(rng: &mut R, mean: f64, sd: f64, lo: f64, hi: f64) -> f64 {
    if sd < f64::EPSILON || !(lo < hi) {
        return mean.clamp(lo.min(hi), hi.max(lo));
    }
    let (a, b) = ((lo - mean) / sd, (hi - mean) / sd);
    mean + sd * standard(rng, a, b)
}

fn exponential<R: Draw + ?Sized>(rng: &mut R, rate: f64) -> f64 {
    -(1.0 - rng.uniform()).ln() / rate
}

/// A standard normal truncated to [a, b].
fn standard<R: Draw + ?Sized>(rng: &mut R, a: f64, b: f64) -> f64 {
    let e = std::f64::consts::E;
    if a < 0.0 && b > 0.0 && b - a > (2.0 * std::f64::consts::PI).sqrt() {
        loop {
            let z = rng.standard_normal();
            if z >= a && z <= b {
                return z;
            }
        }
    }
    if a >= 0.0
        && b > a + 2.0 * e.sqrt() / (a + (a * a + 4.0).sqrt()) * ((2.0 * a - a * (a * a + 4.0).sqrt()) / 4.0).exp()
    {
        let lambda = (a + (a * a + 4.0).sqrt()) / 2.0;
        loop {
            let z = a + exponential(rng, lambda);
            if rng.uniform() <= (-(z - lambda).powi(2) / 2.0).exp() && z <= b {
                return z;
            }
        }
    }
    if b <= 0.0
        && -a > -b + 2.0 * e.sqrt() / (-b + (b * b + 4.0).sqrt()) * ((2.0 * b + b * (b * b + 4.0).sqrt()) / 4.0).exp()
    {
        let lambda = (-b + (b * b + 4.0).sqrt()) / 2.0;
        loop {
            let z = -b + exponential(rng, lambda);
            if rng.uniform() <= (-(z - lambda).powi(2) / 2.0).exp() && z <= -a {
                return -z;
            }
        }
    }
    loop {
        let z = rng.uniform_in(a, b);
        let k = if a > 0.0 {
            a * a
        } else if b < 0.0 {
            b * b
        } else {
            0.0
        };
        if rng.uniform() <= ((k - z * z) / 2.0).exp() {
            return z;
        }
    }
}

#[cfg(test)]
mod unit {
    use super::*;
    use hal::rng::generator;

    fn moments(mean: f64, sd: f64, lo: f64, hi: f64) -> (f64, f64, f64, f64) {
        let mut g = generator(3);
        let xs: Vec<f64> = (0..40_000).map(|_| sample(&mut g, mean, sd, lo, hi)).collect();
        let m = xs.iter().sum::<f64>() / xs.len() as f64;
        let v = xs.iter().map(|x| (x - m).powi(2)).sum::<f64>() / xs.len() as f64;
        let (min, max) = xs.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
        (m, v, min, max)
    }

    #[test]
    fn draws_stay_inside_and_have_the_truncated_moments() {
        // Symmetric wide truncation: mean 0; [−1, 1] of N(0, 1): variance 0.2911.
        let (m, v, lo, hi) = moments(0.0, 1.0, -1.0, 1.0);
        assert!(lo >= -1.0 && hi <= 1.0 && m.abs() < 0.01 && (v - 0.2911).abs() < 0.01, "{m} {v}");
        // One-sided tail [1, ∞) of N(0, 1): mean φ(1)/(1 − Φ(1)) = 1.5251.
        let (m, _, lo, _) = moments(0.0, 1.0, 1.0, f64::INFINITY);
        assert!(lo >= 1.0 && (m - 1.5251).abs() < 0.01, "{m}");
        let (m, _, _, hi) = moments(0.0, 1.0, f64::NEG_INFINITY, -1.0);
        assert!(hi <= -1.0 && (m + 1.5251).abs() < 0.01, "{m}");
        // Narrow interval far from the mean: uniform-like rejection sampling.
        let (_, _, lo, hi) = moments(0.0, 1.0, 3.0, 3.2);
        assert!(lo >= 3.0 && hi <= 3.2);
        // Degenerate sd: the mean, clamped.
        assert_eq!(sample(&mut generator(1), 7.0, 0.0, 0.0, 5.0), 5.0);
    }
}
