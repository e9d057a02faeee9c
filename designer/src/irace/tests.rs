//! Elimination tests of the race, as irace applies them.
//!
//! Costs are minimised: rank 1 is the lowest cost. Ties get average ranks.

use statrs::distribution::{ChiSquared, ContinuousCDF, Normal, StudentsT};

/// Average ranks (1-based) of `values`, ties sharing the mean of their positions.
pub fn ranks(values: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..values.len()).collect();
    order.sort_by(|&a, &b| values[a].total_cmp(&values[b]));
    let mut r = vec![0.0; values.len()];
    let mut i = 0;
    while i < order.len() {
        let mut j = i;
        while j + 1 < order.len() && values[order[j + 1]] == values[order[i]] {
            j += 1;
        }
        let rank = (i + j) as f64 / 2.0 + 1.0;
        for &k in &order[i..=j] {
            r[k] = rank;
        }
        i = j + 1;
    }
    r
}

/// Sizes of the groups of tied values (only groups of 2 or more).
pub fn tie_groups(values: &[f64]) -> Vec<usize> {
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    let mut groups = Vec::new();
    let mut i = 0;
    while i < sorted.len() {
        let mut j = i;
        while j + 1 < sorted.len() && sorted[j + 1] == sorted[i] {
            j += 1;
        }
        if j > i {
            groups.push(j - i + 1);
        }
        i = j + 1;
    }
    groups
}

/// The Friedman test of `rows` (blocks) × k treatments.
#[derive(Debug, Clone, PartialEq)]
pub struct Friedman {
    /// Tie-corrected statistic T, χ² with k − 1 degrees of freedom.
    pub statistic: f64,
    /// P(χ²_{k−1} > T); NaN when every row is all ties.
    pub p_value: f64,
    /// Rank sums R_j.
    pub rank_sums: Vec<f64>,
    /// A = Σ r_ij².
    pub sum_squared_ranks: f64,
    /// Blocks.
    pub n: usize,
    /// Treatments.
    pub k: usize,
}

/// The Friedman test on a rectangular matrix (`rows[i][j]` = cost of treatment j in block i).
pub fn friedman(rows: &[Vec<f64>]) -> Friedman {
    let n = rows.len();
    let k = rows.first().map_or(0, Vec::len);
    let mut rank_sums = vec![0.0; k];
    let mut a = 0.0;
    let mut ties = 0.0;
    for row in rows {
        for (j, r) in ranks(row).into_iter().enumerate() {
            rank_sums[j] += r;
            a += r * r;
        }
        ties += tie_groups(row).iter().map(|&t| (t * t * t - t) as f64).sum::<f64>();
    }
    let (nf, kf) = (n as f64, k as f64);
    let centre = nf * (kf + 1.0) / 2.0;
    let numerator = 12.0 * rank_sums.iter().map(|r| (r - centre).powi(2)).sum::<f64>();
    let denominator = nf * kf * (kf + 1.0) - ties / (kf - 1.0);
    let statistic = numerator / denominator;
    let p_value =
        if statistic.is_finite() && k > 1 { ChiSquared::new(kf - 1.0).expect("k > 1").sf(statistic) } else { f64::NAN };
    Friedman { statistic, p_value, rank_sums, sum_squared_ranks: a, n, k }
}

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

/// The two-sided Wilcoxon signed-rank test of paired differences `d` (R's `wilcox.test(paired =
/// TRUE)` with `exact = NULL`, `correct = TRUE`): zeros dropped; exact p-value when fewer than 50
/// remain and there are neither zeros nor tied magnitudes, else the normal approximation with
/// continuity correction.
pub fn signed_rank_p(d: &[f64]) -> f64 {
    let had_zero = d.contains(&0.0);
    let nonzero: Vec<f64> = d.iter().copied().filter(|&x| x != 0.0).collect();
    let n = nonzero.len();
    if n == 0 {
        return f64::NAN;
    }
    let magnitudes: Vec<f64> = nonzero.iter().map(|x| x.abs()).collect();
    let r = ranks(&magnitudes);
    let v: f64 = nonzero.iter().zip(&r).filter(|(x, _)| **x > 0.0).map(|(_, r)| r).sum();
    let ties = tie_groups(&magnitudes);
    let nf = n as f64;
    if n < 50 && !had_zero && ties.is_empty() {
        // Null distribution of V: counts of subsets of {1..n} by sum.
        let max = n * (n + 1) / 2;
        let mut counts = vec![0f64; max + 1];
        counts[0] = 1.0;
        for i in 1..=n {
            for s in (i..=max).rev() {
                counts[s] += counts[s - i];
            }
        }
        let total: f64 = counts.iter().sum();
        let v = v.round() as usize;
        let p = if (v as f64) > nf * (nf + 1.0) / 4.0 {
            counts[v..].iter().sum::<f64>() / total
        } else {
            counts[..=v].iter().sum::<f64>() / total
        };
        return (2.0 * p).min(1.0);
    }
    let mean = nf * (nf + 1.0) / 4.0;
    let correction: f64 = ties.iter().map(|&t| (t * t * t - t) as f64).sum::<f64>() / 48.0;
    let sigma = (nf * (nf + 1.0) * (2.0 * nf + 1.0) / 24.0 - correction).sqrt();
    let diff = v - mean;
    let z = (diff - 0.5 * diff.signum()) / sigma;
    let phi = Normal::new(0.0, 1.0).expect("standard normal").cdf(z);
    2.0 * phi.min(1.0 - phi)
}

/// Hodges–Lehmann pseudo-median of `d`: the median of the Walsh averages (d_i + d_j)/2, i ≤ j.
pub fn pseudo_median(d: &[f64]) -> f64 {
    let mut walsh = Vec::with_capacity(d.len() * (d.len() + 1) / 2);
    for i in 0..d.len() {
        for j in i..d.len() {
            walsh.push((d[i] + d[j]) / 2.0);
        }
    }
    walsh.sort_by(f64::total_cmp);
    crate::stats::quantile(&walsh, 0.5)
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
    let p = signed_rank_p(&d);
    if !(p < alpha) {
        return [true, true];
    }
    let nonzero: Vec<f64> = d.into_iter().filter(|&x| x != 0.0).collect();
    if pseudo_median(&nonzero) <= 0.0 { [true, false] } else { [false, true] }
}

#[cfg(test)]
mod unit {
    use super::*;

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
        assert!((signed_rank_p(&d) - 0.0390625).abs() < 1e-9, "{}", signed_rank_p(&d));
        // With ties, the normal approximation: d = (1, 1, 2, −3, 4): ranks 1.5, 1.5, 3, 4, 5;
        // V = 11, mean 7.5, σ² = 13.75 − 6/48 = 13.625, z = (11 − 7.5 − 0.5)/3.691 = 0.8127.
        let p = signed_rank_p(&[1.0, 1.0, 2.0, -3.0, 4.0]);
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
