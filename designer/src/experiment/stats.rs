//! Statistics: summaries of scores, and the tests the paper reports (Wilcoxon rank-sum and
//! signed-rank, Friedman), with R's conventions.
//!
//! Ranks are ascending (rank 1 = smallest value) with ties averaged; feed negated scores where
//! rank 1 must be the best.

use fsm_format::Method;
use hal::rng::{Draw, generator};
use serde::Serialize;
use statrs::distribution::{ChiSquared, ContinuousCDF, Normal};

/// The level below which the experiment's tests call a difference significant (the paper's 95 %).
pub const ALPHA: f64 = 0.05;

/// 2·min(Φ(z), 1 − Φ(z)).
/// A statistic's distance from its mean, half a unit nearer zero (the continuity correction);
/// no nearer than zero itself: R's `sign(0)` is 0, where Rust's `0f64.signum()` is 1.
fn continuity_corrected(diff: f64) -> f64 {
    if diff == 0.0 { 0.0 } else { diff - 0.5 * diff.signum() }
}

/// From the upper tail at |z|, not 1 − Φ(z): that rounds to 0 beyond z ≈ 8.3, so one order
/// of a pair's arguments gave p = 0 and the other R's 3.6e-21 (found by a review against R).
fn two_sided_normal(z: f64) -> f64 {
    2.0 * Normal::new(0.0, 1.0).expect("standard normal").sf(z.abs())
}

/// Five-number summary and mean. Quartiles use R's default (type 7) interpolation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Summary {
    /// Median.
    pub median: f64,
    /// First quartile.
    pub q1: f64,
    /// Third quartile.
    pub q3: f64,
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
    /// Arithmetic mean.
    pub mean: f64,
}

/// The p-quantile of `sorted` (ascending, non-empty), R type 7: linear interpolation between
/// order statistics at h = (n − 1)p.
pub fn quantile(sorted: &[f64], p: f64) -> f64 {
    let h = (sorted.len() - 1) as f64 * p;
    let (lo, hi) = (h.floor() as usize, h.ceil() as usize);
    // Equal neighbours are the quantile, as R takes them: interpolating between two infinities
    // would give NaN.
    if sorted[lo] == sorted[hi] {
        return sorted[lo];
    }
    sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
}

impl Summary {
    /// The summary of `values`, or `None` if there are none.
    pub fn of(values: &[f64]) -> Option<Summary> {
        if values.is_empty() {
            return None;
        }
        let mut sorted = values.to_vec();
        sorted.sort_by(f64::total_cmp);
        Some(Summary {
            median: quantile(&sorted, 0.5),
            q1: quantile(&sorted, 0.25),
            q3: quantile(&sorted, 0.75),
            min: sorted[0],
            max: sorted[sorted.len() - 1],
            mean: values.iter().sum::<f64>() / values.len() as f64,
        })
    }
}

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

/// Σ(t³ − t) over tie groups of sizes `ties`: the tie correction of the rank tests.
fn tie_term(ties: &[usize]) -> f64 {
    ties.iter().map(|&t| (t * t * t - t) as f64).sum()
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
        ties += tie_term(&tie_groups(row));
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

/// The result of a test: its statistic and two-sided p-value.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Test {
    /// W (rank-sum), V (signed-rank).
    pub statistic: f64,
    /// Two-sided p-value.
    pub p_value: f64,
    /// Whether the p-value is exact (else the normal approximation with continuity correction).
    pub exact: bool,
}

/// The two-sided Wilcoxon signed-rank test of paired differences `d` (R's `wilcox.test(paired =
/// TRUE)` with `exact = NULL`, `correct = TRUE`): zeros dropped; exact p-value when fewer than 50
/// remain and there are neither zeros nor tied magnitudes, else the normal approximation with
/// continuity correction.
pub fn signed_rank(d: &[f64]) -> Test {
    let had_zero = d.contains(&0.0);
    let nonzero: Vec<f64> = d.iter().copied().filter(|&x| x != 0.0).collect();
    let n = nonzero.len();
    if n == 0 {
        return Test { statistic: 0.0, p_value: f64::NAN, exact: false };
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
        let vi = v.round() as usize;
        let p = if v > nf * (nf + 1.0) / 4.0 {
            counts[vi..].iter().sum::<f64>() / total
        } else {
            counts[..=vi].iter().sum::<f64>() / total
        };
        return Test { statistic: v, p_value: (2.0 * p).min(1.0), exact: true };
    }
    let mean = nf * (nf + 1.0) / 4.0;
    let correction = tie_term(&ties) / 48.0;
    let sigma = (nf * (nf + 1.0) * (2.0 * nf + 1.0) / 24.0 - correction).sqrt();
    let z = continuity_corrected(v - mean) / sigma;
    Test { statistic: v, p_value: two_sided_normal(z), exact: false }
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
    quantile(&walsh, 0.5)
}

/// The two-sided Wilcoxon rank-sum (Mann–Whitney) test of samples `x` and `y`, as R's
/// `wilcox.test(x, y)` with its defaults: W = Σ ranks(x) − n_x(n_x + 1)/2; exact p-value when both
/// samples have fewer than 50 values and there are no ties, else the normal approximation with
/// tie correction and continuity correction.
pub fn rank_sum(x: &[f64], y: &[f64]) -> Test {
    let (nx, ny) = (x.len(), y.len());
    let pooled: Vec<f64> = x.iter().chain(y).copied().collect();
    let r = ranks(&pooled);
    let w = r[..nx].iter().sum::<f64>() - (nx * (nx + 1)) as f64 / 2.0;
    let ties = tie_groups(&pooled);
    let (nxf, nyf) = (nx as f64, ny as f64);
    if nx < 50 && ny < 50 && ties.is_empty() {
        // Null distribution of W: c(m, n, u) ways for m x's and n y's to give W = u. The
        // largest value is an x (adding n) or a y (adding 0):
        // c(m, n, u) = c(m − 1, n, u − n) + c(m, n − 1, u), rolled over m.
        let max = nx * ny;
        let mut table = vec![vec![0f64; max + 1]; ny + 1];
        for row in table.iter_mut() {
            row[0] = 1.0;
        }
        for _ in 1..=nx {
            let mut next = vec![vec![0f64; max + 1]; ny + 1];
            next[0][0] = 1.0;
            for n in 1..=ny {
                for u in 0..=max {
                    let largest_is_x = if u >= n { table[n][u - n] } else { 0.0 };
                    next[n][u] = largest_is_x + next[n - 1][u];
                }
            }
            table = next;
        }
        let counts = &table[ny];
        let total: f64 = counts.iter().sum();
        let wi = w.round() as usize;
        let p = if w <= nxf * nyf / 2.0 { counts[..=wi].iter().sum::<f64>() } else { counts[wi..].iter().sum::<f64>() }
            / total;
        return Test { statistic: w, p_value: (2.0 * p).min(1.0), exact: true };
    }
    let n = nxf + nyf;
    let mean = nxf * nyf / 2.0;
    let correction = tie_term(&ties) / (n * (n - 1.0));
    let sigma = (nxf * nyf / 12.0 * ((n + 1.0) - correction)).sqrt();
    // When every value ties, σ = 0 and the statistic is its mean: z = 0/0 and p is NaN, as R's.
    let z = continuity_corrected(w - mean) / sigma;
    Test { statistic: w, p_value: two_sided_normal(z), exact: false }
}

/// How often a study with `n` designs per group would find the group `better` significantly
/// better than `worse` (two-sided rank-sum p < [`ALPHA`], `better`'s median the higher), if its
/// designs were like these: the share of `draws` subsamples, `n` of each group drawn without
/// replacement, that do. `None` unless 0 < `n` ≤ both groups' sizes and `draws` > 0.
///
/// Subsamples of a finite group vary less than fresh designs would, the more so as `n` nears
/// the group's size, so this overstates the power of a larger `n`.
pub fn subsample_power(better: &[f64], worse: &[f64], n: usize, draws: usize, seed: u64) -> Option<f64> {
    if n == 0 || n > better.len() || n > worse.len() || draws == 0 {
        return None;
    }
    let mut rng = generator(seed);
    let (mut a, mut b) = (better.to_vec(), worse.to_vec());
    let found = (0..draws)
        .filter(|_| {
            rng.shuffle(&mut a);
            rng.shuffle(&mut b);
            let (x, y) = (&a[..n], &b[..n]);
            let higher = match (Summary::of(x), Summary::of(y)) {
                (Some(sx), Some(sy)) => sx.median > sy.median,
                _ => false,
            };
            higher && rank_sum(x, y).p_value < ALPHA
        })
        .count();
    Some(found as f64 / draws as f64)
}

/// A method's average rank in a Friedman test over blocks, with its 95 % interval half-width.
#[derive(Debug, Clone, PartialEq)]
pub struct AverageRanks {
    /// Methods in plan order.
    pub methods: Vec<Method>,
    /// Average rank of each (1 = best).
    pub ranks: Vec<f64>,
    /// Half-width of each interval: CD / (2b).
    pub half_width: f64,
    /// Blocks used.
    pub blocks: usize,
    /// Friedman p-value.
    pub p_value: f64,
}

/// The Friedman aggregate over `blocks` (each: one score per method, higher is better), with
/// the intervals the paper plots: r̄_j ± CD/(2b), CD = t_{0.975,(b−1)(k−1)} ·
/// sqrt(2(bA − ΣR²)/((b−1)(k−1))) on rank sums.
pub fn average_ranks(methods: &[Method], blocks: &[Vec<f64>]) -> Option<AverageRanks> {
    let b = blocks.len();
    let k = methods.len();
    if b < 2 || k < 2 {
        return None;
    }
    let costs: Vec<Vec<f64>> = blocks.iter().map(|row| row.iter().map(|s| -s).collect()).collect();
    let f = friedman(&costs);
    let cd = f.critical_difference(ALPHA);
    Some(AverageRanks {
        methods: methods.to_vec(),
        ranks: f.rank_sums.iter().map(|r| r / b as f64).collect(),
        half_width: cd / (2.0 * b as f64),
        blocks: b,
        p_value: f.p_value,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// (name, statistic, p-value) computed by R: `designer/tests/r/vectors.R`, whose output is
    /// `designer/tests/r/vectors.txt`.
    fn r_vector(name: &str) -> (f64, f64) {
        let text = include_str!("../../tests/r/vectors.txt");
        let line = text.lines().find(|l| l.split_whitespace().next() == Some(name)).expect("vector present");
        let f: Vec<f64> = line.split_whitespace().skip(1).map(|v| v.parse().unwrap()).collect();
        (f[0], *f.get(1).unwrap_or(&f64::NAN))
    }

    fn matches_r(name: &str, t: Test) {
        let (statistic, p) = r_vector(name);
        assert!((t.statistic - statistic).abs() < 1e-6, "{name}: statistic {} vs R {statistic}", t.statistic);
        assert!((t.p_value - p).abs() < 1e-6, "{name}: p {} vs R {p}", t.p_value);
    }

    #[test]
    fn rank_sum_matches_r_with_and_without_ties() {
        let x1 = [0.80, 0.83, 1.89, 1.04, 1.45, 1.38, 1.91, 1.64, 0.73, 1.46];
        let y1 = [1.15, 0.88, 0.90, 0.74, 1.21];
        let t = rank_sum(&x1, &y1);
        assert!(t.exact);
        matches_r("ranksum-exact", t);
        let t = rank_sum(&[1.0, 2.0, 2.0, 3.0, 4.0, 5.0, 5.0, 5.0], &[2.0, 3.0, 3.0, 6.0, 7.0, 7.0]);
        assert!(!t.exact);
        matches_r("ranksum-ties", t);
        let x3 = [
            24000., 23500., 22980., 24000., 21000., 19990., 23500., 22000., 20500., 23999., 24000., 18000., 22500.,
            23100.,
        ];
        let y3 = [
            15000., 16000., 24000., 12000., 17000., 15500., 16000., 19000., 14000., 18000., 21000., 16500., 13000.,
            17500.,
        ];
        matches_r("ranksum-scores-ties", rank_sum(&x3, &y3));
        matches_r(
            "ranksum-exact-2",
            rank_sum(&[31.5, 12.25, 40.0, 7.75, 18.5, 22.0, 35.0, 9.5], &[30.0, 28.5, 41.0, 36.5, 44.0, 39.0, 25.5]),
        );
        let x5: Vec<f64> = (0..).map(|i| 1.0 + 1.7 * i as f64).take_while(|&v| v <= 100.0).collect();
        let y5: Vec<f64> = (0..).map(|i| 3.0 + 2.1 * i as f64).take_while(|&v| v <= 120.0 + 1e-9).collect();
        assert!(x5.len() >= 50);
        matches_r("ranksum-large", rank_sum(&x5, &y5));
        // Regression: a statistic at its mean was corrected away from it (p 0.665, R's 1), and
        // samples that all tie gave p = 0, "significant", where R gives NaN.
        matches_r("ranksum-at-mean", rank_sum(&[60.0, 40.0], &[60.0, 40.0]));
        let tied = rank_sum(&[100.0; 3], &[100.0; 3]);
        assert!(tied.p_value.is_nan() && r_vector("ranksum-all-tied").1.is_nan(), "{tied:?}");
        assert!(!(tied.p_value < ALPHA));
        // Far in the tail, either order (found by a review: 1 − Φ(z) rounded one order to 0).
        // R: wilcox.test(101:160, 1:60)$p.value = 3.5565709749847715e-21, either order.
        let (high, low): (Vec<f64>, Vec<f64>) =
            ((101..=160).map(f64::from).collect(), (1..=60).map(f64::from).collect());
        for p in [rank_sum(&high, &low).p_value, rank_sum(&low, &high).p_value] {
            assert!((p / 3.5565709749847715e-21 - 1.0).abs() < 1e-9, "{p:e}");
        }
    }

    #[test]
    fn friedman_matches_r_with_and_without_ties() {
        let check = |name: &str, rows: Vec<Vec<f64>>| {
            let f = friedman(&rows);
            matches_r(name, Test { statistic: f.statistic, p_value: f.p_value, exact: false });
        };
        check(
            "friedman-scores-ties",
            vec![
                vec![24000., 20000., 12000., 18000.],
                vec![23000., 23000., 11000., 19000.],
                vec![22000., 21000., 21000., 17000.],
                vec![24000., 19000., 15000., 15000.],
                vec![21000., 22000., 9000., 16000.],
                vec![20000., 20000., 20000., 20000.],
                vec![23500., 18000., 14000., 21000.],
            ],
        );
        check(
            "friedman-5",
            vec![
                vec![1., 2., 3., 4., 5.],
                vec![2., 1., 4., 3., 5.],
                vec![1., 3., 2., 5., 4.],
                vec![2., 2., 3., 3., 1.],
                vec![5., 4., 3., 2., 1.],
                vec![1., 2., 3., 4., 5.],
            ],
        );
    }

    #[test]
    fn signed_rank_matches_r() {
        let x = [1.83, 0.50, 1.62, 2.48, 1.68, 1.88, 1.55, 3.06, 1.30];
        #[allow(clippy::approx_constant)] // 3.14 is a measurement of R's example, not π
        let y = [0.878, 0.647, 0.598, 2.05, 1.06, 1.29, 1.06, 3.14, 1.29];
        let d: Vec<f64> = x.iter().zip(&y).map(|(a, b)| a - b).collect();
        matches_r("signedrank-exact", signed_rank(&d));
        matches_r("signedrank-ties", signed_rank(&[1.0, 1.0, 2.0, -3.0, 4.0, 0.0, 2.0]));
        matches_r("signedrank-at-mean", signed_rank(&[1.0, -1.0, 2.0, -2.0]));
    }

    #[test]
    fn t_quantiles_match_r() {
        use statrs::distribution::StudentsT;
        for (name, df) in [("qt-0.975-6", 6.0), ("qt-0.975-39", 39.0)] {
            let (q, _) = r_vector(name);
            assert!((StudentsT::new(0.0, 1.0, df).unwrap().inverse_cdf(0.975) - q).abs() < 1e-6);
        }
    }

    #[test]
    fn quartiles_follow_r_type_7() {
        // R: quantile(c(1, 2, 3, 4, 10)) gives 1 2 3 4 10; quantile(1:4) gives 1 1.75 2.5 3.25 4.
        let s = Summary::of(&[10.0, 1.0, 3.0, 2.0, 4.0]).unwrap();
        assert_eq!((s.min, s.q1, s.median, s.q3, s.max, s.mean), (1.0, 2.0, 3.0, 4.0, 10.0, 4.0));
        let s = Summary::of(&[4.0, 3.0, 2.0, 1.0]).unwrap();
        assert_eq!((s.q1, s.median, s.q3), (1.75, 2.5, 3.25));
        assert!(Summary::of(&[]).is_none());
        // R: quantile(c(1, Inf, Inf)) gives 1 Inf Inf Inf Inf (interpolating gave NaN).
        let s = Summary::of(&[1.0, f64::INFINITY, f64::INFINITY]).unwrap();
        assert_eq!((s.min, s.q1, s.median, s.q3), (1.0, f64::INFINITY, f64::INFINITY, f64::INFINITY));
    }

    #[test]
    fn subsample_power_grows_with_the_sample_and_needs_a_real_difference() {
        let worse: Vec<f64> = (0..14).map(f64::from).collect();
        let better: Vec<f64> = (0..14).map(|v| f64::from(v) + 6.0).collect();
        let power = |n| subsample_power(&better, &worse, n, 2000, 7).unwrap();
        let (p3, p5, p10) = (power(3), power(5), power(10));
        // Three against three can never reach p < 0.05 (its smallest two-sided p is 0.1).
        assert_eq!(p3, 0.0);
        assert!(0.05 < p5 && p5 < p10 && p10 <= 1.0, "{p5} {p10}");
        // The whole groups, or the groups swapped.
        assert_eq!(power(14), if rank_sum(&better, &worse).p_value < 0.05 { 1.0 } else { 0.0 });
        assert_eq!(subsample_power(&worse, &better, 10, 2000, 7), Some(0.0));
        // The same seed draws the same subsamples; impossible sizes give nothing.
        assert_eq!(subsample_power(&better, &worse, 5, 2000, 7), Some(p5));
        assert_eq!(subsample_power(&better, &worse, 15, 10, 7), None);
        assert_eq!(subsample_power(&better, &worse, 0, 10, 7), None);
        assert_eq!(subsample_power(&better, &worse, 5, 0, 7), None);
    }

    #[test]
    fn average_ranks_and_intervals_worked_by_hand() {
        // Three blocks, A always best, C always worst: ranks 1, 2, 3; no within-block spread:
        // bA − ΣR² = 3·42 − (9 + 36 + 81) = 0, so the intervals have zero width.
        let methods = [Method::Gianduja, Method::Chocolate, Method::EvoCom];
        let blocks = vec![vec![30.0, 20.0, 10.0]; 3];
        let r = average_ranks(&methods, &blocks).unwrap();
        assert_eq!(r.ranks, [1.0, 2.0, 3.0]);
        assert_eq!(r.half_width, 0.0);
        // Swap A and B in one block: R = (4, 5, 9), A = 42, bA − ΣR² = 126 − 122 = 4, df = 4:
        // CD = t_{0.975,4}·sqrt(2·4/4) = 2.776445·1.414214; half = CD/6.
        let mut blocks = blocks;
        blocks[0] = vec![20.0, 30.0, 10.0];
        let r = average_ranks(&methods, &blocks).unwrap();
        assert!((r.ranks[0] - 4.0 / 3.0).abs() < 1e-12 && (r.ranks[1] - 5.0 / 3.0).abs() < 1e-12);
        assert!((r.half_width - 2.776445 * 2f64.sqrt() / 6.0).abs() < 1e-5, "{}", r.half_width);
    }
}
