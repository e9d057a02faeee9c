//! Elimination tests of the race, as irace applies them: Friedman with Conover's post-hoc
//! against the best, and the rule for two candidates.
//!
//! Costs are minimised: rank 1 is the lowest cost.

use statrs::distribution::{ContinuousCDF, StudentsT};

pub use crate::experiment::stats::{Friedman, friedman, pseudo_median, ranks, signed_rank, tie_groups};

impl Friedman {
    /// Conover's critical difference of rank sums at confidence 1 − α:
    /// t_{1−α/2, (n−1)(k−1)} · sqrt(2(nA − ΣR²) / ((n−1)(k−1))).
    pub fn critical_difference(&self, alpha: f64) -> f64 {
        let df = ((self.n - 1) * (self.k - 1)) as f64;
        if df <= 0.0 {
            return f64::INFINITY;
        }
        let t = StudentsT::new(0.0, 1.0, df).expect("df > 0").inverse_cdf(1.0 - alpha / 2.0);
        let sum_r2: f64 = self.rank_sums.iter().map(|r| r * r).sum();
        let spread = (2.0 * (self.n as f64 * self.sum_squared_ranks - sum_r2) / df).max(0.0);
        t * spread.sqrt()
    }

    /// Which treatments survive at confidence 1 − α: all of them unless p < α; otherwise those
    /// whose rank sum is within the critical difference of the best.
    pub fn survivors(&self, alpha: f64) -> Vec<bool> {
        if !(self.p_value < alpha) {
            return vec![true; self.k];
        }
        let best = self.rank_sums.iter().copied().fold(f64::INFINITY, f64::min);
        let cd = self.critical_difference(alpha);
        self.rank_sums.iter().map(|r| r - best <= cd).collect()
    }
}

/// irace's rule for two survivors (costs `a` and `b` on the same rows): which survive.
pub fn two_survivors(a: &[f64], b: &[f64], alpha: f64) -> [bool; 2] {
    let d: Vec<f64> = a.iter().zip(b).map(|(x, y)| x - y).collect();
    if d.iter().all(|&x| x <= 0.0) {
        return [true, false];
    }
    if d.iter().all(|&x| x >= 0.0) {
        return [false, true];
    }
    let p = signed_rank(&d).p_value;
    if !(p < alpha) {
        return [true, true];
    }
    let nonzero: Vec<f64> = d.into_iter().filter(|&x| x != 0.0).collect();
    if pseudo_median(&nonzero) <= 0.0 { [true, false] } else { [false, true] }
}

#[cfg(test)]
mod unit {
    use super::*;
    use statrs::distribution::Normal;

    #[test]
    fn ranks_average_ties() {
        assert_eq!(ranks(&[3.0, 1.0, 3.0, 2.0]), [3.5, 1.0, 3.5, 2.0]);
        assert_eq!(tie_groups(&[3.0, 1.0, 3.0, 3.0, 2.0, 2.0]), [2, 3]);
    }

    /// R's documented example: `friedman.test(RoundingTimes)` gives
    /// Friedman chi-squared = 11.143, df = 2, p-value = 0.003805.
    #[test]
    fn friedman_matches_r_on_rounding_times() {
        let data = [
            [5.40, 5.50, 5.55],
            [5.85, 5.70, 5.75],
            [5.20, 5.60, 5.50],
            [5.55, 5.50, 5.40],
            [5.90, 5.85, 5.70],
            [5.45, 5.55, 5.60],
            [5.40, 5.40, 5.35],
            [5.45, 5.50, 5.35],
            [5.25, 5.15, 5.00],
            [5.85, 5.80, 5.70],
            [5.25, 5.20, 5.10],
            [5.65, 5.55, 5.45],
            [5.60, 5.35, 5.45],
            [5.05, 5.00, 4.95],
            [5.50, 5.50, 5.40],
            [5.45, 5.55, 5.50],
            [5.55, 5.55, 5.35],
            [5.45, 5.50, 5.55],
            [5.50, 5.45, 5.25],
            [5.65, 5.60, 5.40],
            [5.70, 5.65, 5.55],
            [6.30, 6.30, 6.25],
        ];
        let rows: Vec<Vec<f64>> = data.iter().map(|r| r.to_vec()).collect();
        let f = friedman(&rows);
        assert!((f.statistic - 11.143).abs() < 5e-4, "{}", f.statistic);
        assert!((f.p_value - 0.003805).abs() < 5e-7, "{}", f.p_value);
    }

    #[test]
    fn conover_critical_difference_worked_by_hand() {
        // 4 blocks, 3 treatments, no ties; treatment 0 always best, 2 always worst.
        let rows = vec![vec![1.0, 2.0, 3.0]; 4];
        let f = friedman(&rows);
        assert_eq!(f.rank_sums, [4.0, 8.0, 12.0]);
        // T = 12·(16 + 0 + 16) / (4·3·4) = 8; p = e^{−4} for χ²₂.
        assert!((f.statistic - 8.0).abs() < 1e-12);
        assert!((f.p_value - (-4.0f64).exp()).abs() < 1e-12);
        // A = 4·14 = 56; nA − ΣR² = 224 − 224 = 0: no within-block spread, CD = 0.
        assert_eq!(f.critical_difference(0.05), 0.0);
        assert_eq!(f.survivors(0.05), [true, false, false]);
        // One block swaps 0 and 1: R = (5, 7, 12), A = 56, nA − ΣR² = 224 − 218 = 6, df = 6:
        // CD = t_{0.975,6}·sqrt(2·6/6) = 2.446912·1.414214 = 3.460475.
        let mut rows = rows;
        rows[0] = vec![2.0, 1.0, 3.0];
        let f = friedman(&rows);
        assert_eq!(f.rank_sums, [5.0, 7.0, 12.0]);
        assert!((f.critical_difference(0.05) - 2.446912 * 2f64.sqrt()).abs() < 1e-5);
        assert_eq!(f.survivors(0.05), [true, true, false]);
    }

    /// R's documented example (Hollander & Wolfe): `wilcox.test(x, y, paired = TRUE,
    /// alternative = "greater")` gives V = 40, p-value = 0.01953; two-sided 0.03906.
    #[test]
    #[allow(clippy::approx_constant)] // 3.14 is a measurement in R's example, not π
    fn signed_rank_matches_r() {
        let x = [1.83, 0.50, 1.62, 2.48, 1.68, 1.88, 1.55, 3.06, 1.30];
        let y = [0.878, 0.647, 0.598, 2.05, 1.06, 1.29, 1.06, 3.14, 1.29];
        let d: Vec<f64> = x.iter().zip(&y).map(|(a, b)| a - b).collect();
        assert!((signed_rank(&d).p_value - 0.0390625).abs() < 1e-9);
        // With ties, the normal approximation: d = (1, 1, 2, −3, 4): ranks 1.5, 1.5, 3, 4, 5;
        // V = 11, mean 7.5, σ² = 13.75 − 6/48 = 13.625, z = (11 − 7.5 − 0.5)/3.691 = 0.8127.
        let p = signed_rank(&[1.0, 1.0, 2.0, -3.0, 4.0]).p_value;
        let z = 3.0 / 13.625f64.sqrt();
        let expected = 2.0 * (1.0 - Normal::new(0.0, 1.0).unwrap().cdf(z));
        assert!((p - expected).abs() < 1e-12, "{p} {expected}");
    }

    #[test]
    fn two_candidates_follow_irace_rules() {
        // One always at least as good: the other goes without a test.
        assert_eq!(two_survivors(&[1.0, 2.0, 3.0], &[1.0, 3.0, 4.0], 0.05), [true, false]);
        assert_eq!(two_survivors(&[2.0, 2.0], &[2.0, 2.0], 0.05), [true, false]);
        assert_eq!(two_survivors(&[5.0, 6.0, 9.0], &[1.0, 2.0, 3.0], 0.05), [false, true]);
        // Mixed signs, few rows: not significant, both stay.
        assert_eq!(two_survivors(&[1.0, 5.0, 2.0], &[2.0, 4.0, 3.0], 0.05), [true, true]);
        // Mixed but clearly in favour of b: b survives.
        let a: Vec<f64> = (0..12).map(|i| 10.0 + i as f64).collect();
        let mut b: Vec<f64> = (0..12).map(|i| i as f64).collect();
        b[0] = 100.0;
        assert_eq!(two_survivors(&a, &b, 0.05), [false, true]);
    }

    #[test]
    fn pseudo_median_of_walsh_averages() {
        // Walsh averages of (1, 2, 6): 1, 1.5, 3.5, 2, 4, 6 → median 3.5 + 2 / 2 = 2.75.
        assert_eq!(pseudo_median(&[1.0, 2.0, 6.0]), 2.75);
    }
}
