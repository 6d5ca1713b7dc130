//! Paired tests of two runs of one protocol, pure functions on numbers: the Wilcoxon
//! signed-rank test, the Hodges-Lehmann estimate of the median difference with its
//! distribution-free confidence interval, and the exact McNemar test of paired successes.
//!
//! Choices, so that a reader can reproduce every figure (they follow SciPy 1.17's
//! `scipy.stats.wilcoxon` with `zero_method='wilcox'`, `correction=True`,
//! `method='auto'`, which `tests/experiment/compare.rs` checks against):
//! - zero differences are left out of the signed-rank test (Wilcoxon's own rule, SciPy's
//!   `wilcox`); tied absolute differences get their average rank;
//! - the p-value is two-sided. [`SignedRankMethod::Auto`] takes the exact null
//!   distribution when there are at most 50 pairs (zeros counted) and neither ties nor
//!   zeros; when there are ties or zeros but at most 13 pairs, the exact distribution of
//!   the statistic over the 2^n sign flips of the ranks as they are (SciPy's permutation
//!   test, which is exhaustive there); otherwise the normal approximation with the tie
//!   correction of the variance and a continuity correction of 0.5;
//! - the exact distributions come from dynamic programming over the doubled ranks (which
//!   are whole numbers even for average ranks), as probabilities, so no count overflows;
//! - with no non-zero difference at all the p-value is 1 (SciPy gives NaN): nothing
//!   speaks against the null hypothesis;
//! - the Hodges-Lehmann estimate is the median of the n(n+1)/2 Walsh averages
//!   (d_i + d_j) / 2, i <= j, of all n differences, zeros included;
//! - its 95% interval is [W_(k), W_(M+1-k)] of the sorted Walsh averages (M of them),
//!   with k the smallest x for which P(T+ <= x) >= 0.025 under the signed-rank null
//!   distribution of n untied ranks (k at least 1), as R's `wilcox.test(conf.int = TRUE)`
//!   takes it: exact up to 50 differences, beyond that from the normal approximation
//!   with a continuity correction, k = ceil(n(n+1)/4 - 0.5 - z sqrt(n(n+1)(2n+1)/24)).
//!   The level it really has is reported beside it (below 95% for n < 6, where no
//!   interval of Walsh averages reaches 95%);
//! - McNemar's test is exact: of the b + c discordant pairs, the two-sided binomial
//!   p-value min(1, 2 P(X <= min(b, c))), X ~ Bin(b + c, 1/2); 1 with no discordant pair.

use super::stats::z_quantile;
use serde::Serialize;
use statrs::distribution::{Binomial, ContinuousCDF, DiscreteCDF, Normal};

/// The most pairs (zeros counted) for which [`SignedRankMethod::Auto`] takes an exact
/// p-value, and the most differences for which the interval's k is exact.
pub const EXACT_MAX_N: usize = 50;

/// The most pairs for which [`SignedRankMethod::Auto`] takes the exact distribution of
/// tied or zero differences (SciPy's exhaustive permutation test).
pub const EXACT_TIES_MAX_N: usize = 13;

/// The most non-zero differences [`SignedRankMethod::Exact`] computes exactly; past it the
/// dynamic programme's cost (n^3) is not worth it and the normal approximation is used.
pub const EXACT_LIMIT: usize = 400;

/// The most Walsh averages listed and sorted outright; past it they are selected by
/// bisection, in O(n log n) memory and time per step.
const WALSH_SORT_MAX: usize = 1 << 20;

/// How the signed-rank p-value is computed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SignedRankMethod {
    /// Exact where SciPy's `method='auto'` is exact, else the normal approximation.
    Auto,
    /// The exact distribution of the ranks as they are (ties included), up to
    /// [`EXACT_LIMIT`] non-zero differences.
    Exact,
    /// The normal approximation with tie and continuity corrections.
    Asymptotic,
}

/// The Wilcoxon signed-rank test of paired differences.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SignedRank {
    /// How many differences (pairs) were given, zeros included.
    pub n: usize,
    /// How many of them are zero (left out of the ranks).
    pub zeros: usize,
    /// The sum of the ranks of the positive differences.
    pub r_plus: f64,
    /// The sum of the ranks of the negative differences.
    pub r_minus: f64,
    /// The two-sided p-value.
    pub p_value: f64,
    /// Whether the p-value is exact (else the normal approximation).
    pub exact: bool,
}

/// The Wilcoxon signed-rank test of the finite `differences` (others are left out), with
/// the p-value computed as `method` says.
pub fn signed_rank(differences: &[f64], method: SignedRankMethod) -> SignedRank {
    let d: Vec<f64> = differences
        .iter()
        .copied()
        .filter(|x| x.is_finite())
        .collect();
    let n = d.len();
    let nonzero: Vec<f64> = d.iter().copied().filter(|&x| x != 0.0).collect();
    let zeros = n - nonzero.len();
    let (ranks, tie_term) = average_ranks(&nonzero);
    let r_plus: f64 = nonzero
        .iter()
        .zip(&ranks)
        .filter(|(x, _)| **x > 0.0)
        .map(|(_, r)| r)
        .sum();
    let m = nonzero.len() as f64;
    let r_minus = m * (m + 1.0) / 2.0 - r_plus;
    if nonzero.is_empty() {
        return SignedRank {
            n,
            zeros,
            r_plus: 0.0,
            r_minus: 0.0,
            p_value: 1.0,
            exact: true,
        };
    }
    let ties = tie_term > 0.0;
    let exact = match method {
        SignedRankMethod::Auto => {
            n <= EXACT_MAX_N && ((!ties && zeros == 0) || n <= EXACT_TIES_MAX_N)
        }
        SignedRankMethod::Exact => nonzero.len() <= EXACT_LIMIT,
        SignedRankMethod::Asymptotic => false,
    };
    let p_value = if exact {
        exact_p(&ranks, r_plus)
    } else {
        normal_p(m, tie_term, r_plus)
    };
    SignedRank {
        n,
        zeros,
        r_plus,
        r_minus,
        p_value,
        exact,
    }
}

/// The average ranks (from 1) of the absolute values of `x`, in `x`'s order, and the tie
/// term sum(t^3 - t) over the groups of t tied values.
fn average_ranks(x: &[f64]) -> (Vec<f64>, f64) {
    let mut order: Vec<usize> = (0..x.len()).collect();
    order.sort_by(|&a, &b| x[a].abs().total_cmp(&x[b].abs()));
    let mut ranks = vec![0.0; x.len()];
    let mut tie_term = 0.0;
    let mut i = 0;
    while i < order.len() {
        let mut j = i + 1;
        while j < order.len() && x[order[j]].abs() == x[order[i]].abs() {
            j += 1;
        }
        // Positions i..j (0-based) share the ranks i+1..=j, whose mean is (i + 1 + j) / 2.
        let rank = (i + 1 + j) as f64 / 2.0;
        for &k in &order[i..j] {
            ranks[k] = rank;
        }
        let t = (j - i) as f64;
        tie_term += t * t * t - t;
        i = j;
    }
    (ranks, tie_term)
}

/// The null distribution of twice R+ for the given ranks: entry s is P(2 R+ = s), each
/// rank's sign + or - with probability 1/2.
fn doubled_rank_distribution(ranks: &[f64]) -> Vec<f64> {
    let weights: Vec<usize> = ranks.iter().map(|r| (2.0 * r).round() as usize).collect();
    let total: usize = weights.iter().sum();
    let mut p = vec![0.0; total + 1];
    p[0] = 1.0;
    let mut reach = 0;
    for &w in &weights {
        reach += w;
        for s in (0..=reach).rev() {
            let with = if s >= w { p[s - w] } else { 0.0 };
            p[s] = 0.5 * p[s] + 0.5 * with;
        }
    }
    p
}

/// The exact two-sided p-value of R+ = `r_plus` under the ranks' null distribution.
fn exact_p(ranks: &[f64], r_plus: f64) -> f64 {
    let dist = doubled_rank_distribution(ranks);
    let t = (2.0 * r_plus).round() as usize;
    let t = t.min(dist.len() - 1);
    let below: f64 = dist[..=t].iter().sum();
    let above: f64 = dist[t..].iter().sum();
    (2.0 * below.min(above)).clamp(0.0, 1.0)
}

/// The two-sided p-value of R+ from the normal approximation of `m` non-zero ranks with
/// the tie term sum(t^3 - t), corrected for continuity.
fn normal_p(m: f64, tie_term: f64, r_plus: f64) -> f64 {
    let mean = m * (m + 1.0) / 4.0;
    let var = (m * (m + 1.0) * (2.0 * m + 1.0) - tie_term / 2.0) / 24.0;
    if var <= 0.0 {
        return 1.0;
    }
    let se = var.sqrt();
    let mut z = (r_plus - mean) / se;
    if z != 0.0 {
        z -= z.signum() * 0.5 / se;
    }
    (2.0 * normal_sf(z.abs())).clamp(0.0, 1.0)
}

/// P(Z > z) for a standard normal Z.
fn normal_sf(z: f64) -> f64 {
    match Normal::new(0.0, 1.0) {
        Ok(n) => n.sf(z),
        Err(_) => f64::NAN,
    }
}

/// P(Z <= z) for a standard normal Z.
fn normal_cdf(z: f64) -> f64 {
    match Normal::new(0.0, 1.0) {
        Ok(n) => n.cdf(z),
        Err(_) => f64::NAN,
    }
}

/// The Hodges-Lehmann estimate of the median difference with its confidence interval.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct HodgesLehmann {
    /// How many differences.
    pub n: usize,
    /// The median of the Walsh averages.
    pub estimate: f64,
    /// The interval [W_(k), W_(M+1-k)] of the sorted Walsh averages.
    pub ci: [f64; 2],
    /// The interval's k (from 1).
    pub k: usize,
    /// The confidence the interval really has, 1 - 2 P(T+ <= k - 1): at least 0.95 where
    /// n allows it.
    pub confidence: f64,
    /// Whether k comes from the exact signed-rank distribution (else the normal one).
    pub exact: bool,
}

/// The Hodges-Lehmann estimate of the finite `differences` (others are left out) with its
/// 95% interval; `None` when there is none.
pub fn hodges_lehmann(differences: &[f64]) -> Option<HodgesLehmann> {
    let mut d: Vec<f64> = differences
        .iter()
        .copied()
        .filter(|x| x.is_finite())
        .collect();
    if d.is_empty() {
        return None;
    }
    d.sort_by(f64::total_cmp);
    let n = d.len();
    let m = n * (n + 1) / 2;
    let (k, confidence, exact) = interval_rank(n);
    let walsh = Walsh::new(&d);
    let estimate = if m % 2 == 1 {
        walsh.kth(m.div_ceil(2))
    } else {
        (walsh.kth(m / 2) + walsh.kth(m / 2 + 1)) / 2.0
    };
    Some(HodgesLehmann {
        n,
        estimate,
        ci: [walsh.kth(k), walsh.kth(m + 1 - k)],
        k,
        confidence,
        exact,
    })
}

/// The k of the 95% interval for n untied differences, the confidence it has, and whether
/// it is exact.
fn interval_rank(n: usize) -> (usize, f64, bool) {
    let alpha_half = (1.0 - super::stats::CONFIDENCE) / 2.0;
    let m = n * (n + 1) / 2;
    if n <= EXACT_MAX_N {
        let ranks: Vec<f64> = (1..=n).map(|r| r as f64).collect();
        let dist = doubled_rank_distribution(&ranks);
        // P(T+ = t) is dist[2t]; the odd entries are zero.
        let mut cdf = 0.0;
        let mut k = 0;
        for t in 0..=m {
            cdf += dist[2 * t];
            if cdf >= alpha_half {
                k = t;
                break;
            }
        }
        let k = k.max(1);
        let below: f64 = (0..k).map(|t| dist[2 * t]).sum();
        (k, (1.0 - 2.0 * below).clamp(0.0, 1.0), true)
    } else {
        let nf = n as f64;
        let mean = nf * (nf + 1.0) / 4.0;
        let sd = (nf * (nf + 1.0) * (2.0 * nf + 1.0) / 24.0).sqrt();
        let z = z_quantile(1.0 - alpha_half);
        let k = ((mean - 0.5 - z * sd).ceil().max(1.0) as usize).min(m);
        let below = normal_cdf((k as f64 - 1.0 + 0.5 - mean) / sd);
        (k, (1.0 - 2.0 * below).clamp(0.0, 1.0), false)
    }
}

/// The Walsh averages of ascending differences, of which the k-th smallest is taken
/// without listing them all when there are many.
struct Walsh<'a> {
    /// The differences, ascending.
    d: &'a [f64],
    /// Every Walsh average, ascending, when there are few enough to list.
    sorted: Option<Vec<f64>>,
}

/// One Walsh average, computed the same way everywhere so that counts agree with values.
fn walsh_average(a: f64, b: f64) -> f64 {
    (a + b) / 2.0
}

impl<'a> Walsh<'a> {
    fn new(d: &'a [f64]) -> Walsh<'a> {
        let n = d.len();
        let sorted = (n * (n + 1) / 2 <= WALSH_SORT_MAX).then(|| {
            let mut w = Vec::with_capacity(n * (n + 1) / 2);
            for i in 0..n {
                for j in i..n {
                    w.push(walsh_average(d[i], d[j]));
                }
            }
            w.sort_by(f64::total_cmp);
            w
        });
        Walsh { d, sorted }
    }

    /// How many Walsh averages are <= v.
    fn count_at_most(&self, v: f64) -> usize {
        let d = self.d;
        let n = d.len();
        // For each i, the j >= i with (d_i + d_j) / 2 <= v are a prefix of i..n, and the
        // prefix's end does not grow as i grows.
        let mut count = 0;
        let mut end = n;
        for i in 0..n {
            while end > i && walsh_average(d[i], d[end - 1]) > v {
                end -= 1;
            }
            if end <= i {
                break;
            }
            count += end - i;
        }
        count
    }

    /// The Walsh averages in (lo, hi], unsorted.
    fn between(&self, lo: f64, hi: f64) -> Vec<f64> {
        let d = self.d;
        let mut out = Vec::new();
        for i in 0..d.len() {
            let start = i + d[i..].partition_point(|&x| walsh_average(d[i], x) <= lo);
            let end = i + d[i..].partition_point(|&x| walsh_average(d[i], x) <= hi);
            out.extend(d[start..end].iter().map(|&x| walsh_average(d[i], x)));
        }
        out
    }

    /// The k-th smallest Walsh average, k from 1 to n(n+1)/2.
    fn kth(&self, k: usize) -> f64 {
        if let Some(w) = &self.sorted {
            return w[k - 1];
        }
        let d = self.d;
        let n = d.len();
        // Bisect (lo, hi] until it holds few enough averages to sort; count(<= lo) < k
        // <= count(<= hi) all along.
        let mut lo = d[0] - (d[n - 1] - d[0]).abs() - 1.0;
        let mut hi = d[n - 1];
        loop {
            let below = self.count_at_most(lo);
            let inside = self.count_at_most(hi) - below;
            if inside <= 4 * n {
                let mut w = self.between(lo, hi);
                w.sort_by(f64::total_cmp);
                return w[k - below - 1];
            }
            let mid = lo + (hi - lo) / 2.0;
            if mid <= lo || mid >= hi {
                // No float between: every average inside is hi.
                return hi;
            }
            if self.count_at_most(mid) >= k {
                hi = mid;
            } else {
                lo = mid;
            }
        }
    }
}

/// The exact McNemar test of paired successes.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct McNemar {
    /// Pairs where the baseline succeeded and the candidate failed (b).
    pub baseline_only: usize,
    /// Pairs where the candidate succeeded and the baseline failed (c).
    pub candidate_only: usize,
    /// The two-sided exact p-value.
    pub p_value: f64,
}

/// The exact McNemar test of `pairs` (baseline success, candidate success).
pub fn mcnemar_exact(pairs: &[(bool, bool)]) -> McNemar {
    let b = pairs.iter().filter(|&&(x, y)| x && !y).count();
    let c = pairs.iter().filter(|&&(x, y)| !x && y).count();
    McNemar {
        baseline_only: b,
        candidate_only: c,
        p_value: binomial_two_sided(b.min(c), b + c),
    }
}

/// min(1, 2 P(X <= k)) for X ~ Bin(m, 1/2); 1 when m is 0.
fn binomial_two_sided(k: usize, m: usize) -> f64 {
    if m == 0 || 2 * k >= m {
        return 1.0;
    }
    match Binomial::new(0.5, m as u64) {
        Ok(b) => (2.0 * b.cdf(k as u64)).clamp(0.0, 1.0),
        Err(_) => 1.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every sign flip of `ranks`: the exact two-sided p-value by enumeration.
    fn enumerate_p(ranks: &[f64], r_plus: f64) -> f64 {
        let n = ranks.len();
        let total = 1u64 << n;
        let (mut below, mut above) = (0u64, 0u64);
        for mask in 0..total {
            let s: f64 = (0..n)
                .filter(|i| mask >> i & 1 == 1)
                .map(|i| ranks[i])
                .sum();
            below += u64::from(s <= r_plus + 1e-9);
            above += u64::from(s >= r_plus - 1e-9);
        }
        (2.0 * below.min(above) as f64 / total as f64).min(1.0)
    }

    fn brute_walsh(d: &[f64]) -> Vec<f64> {
        let mut w = Vec::new();
        for i in 0..d.len() {
            for j in i..d.len() {
                w.push((d[i] + d[j]) / 2.0);
            }
        }
        w.sort_by(f64::total_cmp);
        w
    }

    #[test]
    fn no_difference_gives_p_one_and_estimate_zero() {
        let t = signed_rank(&[], SignedRankMethod::Auto);
        assert_eq!((t.n, t.p_value), (0, 1.0));
        assert_eq!(hodges_lehmann(&[]), None);
        let zeros = [0.0; 7];
        let t = signed_rank(&zeros, SignedRankMethod::Auto);
        assert_eq!((t.n, t.zeros, t.p_value, t.r_plus), (7, 7, 1.0, 0.0));
        let h = hodges_lehmann(&zeros).unwrap();
        assert_eq!((h.estimate, h.ci), (0.0, [0.0, 0.0]));
        assert!(h.confidence.is_finite());
    }

    #[test]
    fn one_difference() {
        let t = signed_rank(&[2.5], SignedRankMethod::Auto);
        // R+ = 1 of {0, 1}: both tails hold probability 1/2, doubled, 1.
        assert_eq!((t.r_plus, t.p_value, t.exact), (1.0, 1.0, true));
        let h = hodges_lehmann(&[2.5]).unwrap();
        assert_eq!((h.estimate, h.ci, h.k), (2.5, [2.5, 2.5], 1));
        assert_eq!(h.confidence, 0.0);
    }

    #[test]
    fn hand_computed_small_case() {
        // d = 1, -2, 3, 4, 5: ranks 1..5, R+ = 13, R- = 2. Of the 32 sign patterns,
        // R- <= 2 in 3 (R- = 0, 1, 2), so p = 2 * 3/32 = 0.1875.
        let t = signed_rank(&[1.0, -2.0, 3.0, 4.0, 5.0], SignedRankMethod::Exact);
        assert_eq!((t.r_plus, t.r_minus), (13.0, 2.0));
        assert!((t.p_value - 0.1875).abs() < 1e-15, "{}", t.p_value);
        // All positive, n = 6: p = 2/64.
        let t = signed_rank(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0], SignedRankMethod::Auto);
        assert!((t.p_value - 2.0 / 64.0).abs() < 1e-15);
    }

    #[test]
    fn ties_are_exact_over_the_sign_flips_of_average_ranks() {
        let d = [1.0, -1.0, 2.0, 2.0, -3.0, 4.0, 4.0, 4.0, 0.0];
        let t = signed_rank(&d, SignedRankMethod::Auto);
        assert!(t.exact);
        let nonzero: Vec<f64> = d.iter().copied().filter(|&x| x != 0.0).collect();
        let (ranks, tie_term) = average_ranks(&nonzero);
        assert_eq!(ranks, vec![1.5, 1.5, 3.5, 3.5, 5.0, 7.0, 7.0, 7.0]);
        assert_eq!(tie_term, 6.0 + 6.0 + 24.0);
        assert!((t.p_value - enumerate_p(&ranks, t.r_plus)).abs() < 1e-12);
    }

    #[test]
    fn all_ties() {
        let d = [0.5; 20];
        let t = signed_rank(&d, SignedRankMethod::Auto);
        // One group of 20 ties, 20 pairs: the normal approximation with its tie term.
        assert!(!t.exact);
        assert!(t.p_value > 0.0 && t.p_value < 1e-3, "{}", t.p_value);
        let h = hodges_lehmann(&d).unwrap();
        assert_eq!((h.estimate, h.ci), (0.5, [0.5, 0.5]));
    }

    #[test]
    fn exact_p_matches_enumeration() {
        let d = [
            0.3, -1.2, 2.2, 0.7, -0.1, 1.9, 3.3, -2.8, 0.9, 1.4, 2.5, -0.6,
        ];
        let t = signed_rank(&d, SignedRankMethod::Exact);
        let (ranks, _) = average_ranks(&d);
        assert!((t.p_value - enumerate_p(&ranks, t.r_plus)).abs() < 1e-12);
    }

    #[test]
    fn normal_approximation_is_near_the_exact_p_for_many_pairs() {
        let d: Vec<f64> = (1..=40)
            .map(|i| (i as f64) * if i % 3 == 0 { -1.0 } else { 1.0 })
            .collect();
        let exact = signed_rank(&d, SignedRankMethod::Exact).p_value;
        let normal = signed_rank(&d, SignedRankMethod::Asymptotic).p_value;
        assert!((exact - normal).abs() < 2e-3, "{exact} {normal}");
    }

    #[test]
    fn interval_rank_matches_the_tables() {
        // Critical values of the signed-rank statistic, two-sided 0.05 (P(T <= c) <=
        // 0.025): n = 6: 0, n = 10: 8, n = 20: 52; k = c + 1.
        assert_eq!(interval_rank(6).0, 1);
        assert_eq!(interval_rank(10).0, 9);
        assert_eq!(interval_rank(20).0, 53);
        assert!(interval_rank(10).1 >= 0.95);
        // n <= 5: no interval reaches 95%; k = 1, the range of the differences.
        assert_eq!(interval_rank(5), (1, 1.0 - 2.0 / 32.0, true));
        // The normal k beside the exact one at the switch.
        let exact = interval_rank(50).0 as i64;
        let nf = 50.0f64;
        let mean = nf * (nf + 1.0) / 4.0;
        let sd = (nf * (nf + 1.0) * (2.0 * nf + 1.0) / 24.0).sqrt();
        let normal = (mean - 0.5 - z_quantile(0.975) * sd).ceil() as i64;
        assert!((exact - normal).abs() <= 1, "{exact} {normal}");
    }

    #[test]
    fn hodges_lehmann_matches_brute_force() {
        let d = [0.3, -1.2, 2.2, 0.7, -0.1, 1.9, 3.3, -2.8, 0.9, 1.4];
        let h = hodges_lehmann(&d).unwrap();
        let w = brute_walsh(&d);
        assert_eq!(w.len(), 55);
        assert_eq!(h.estimate, w[27]);
        assert_eq!(h.ci, [w[8], w[46]]);
    }

    #[test]
    fn walsh_selection_matches_sorting() {
        // Ties and repeated values, so that bisection meets runs of equal averages.
        let mut d: Vec<f64> = (0..300)
            .map(|i| ((i * 7919 % 101) as f64 - 50.0) / 8.0)
            .collect();
        d.sort_by(f64::total_cmp);
        let w = brute_walsh(&d);
        let sel = Walsh {
            d: &d,
            sorted: None,
        };
        for k in [
            1,
            2,
            17,
            w.len() / 3,
            w.len() / 2,
            w.len() / 2 + 1,
            w.len() - 1,
            w.len(),
        ] {
            assert_eq!(sel.kth(k), w[k - 1], "k = {k}");
        }
        let same = vec![1.25; 200];
        let sel = Walsh {
            d: &same,
            sorted: None,
        };
        assert_eq!(sel.kth(5000), 1.25);
    }

    #[test]
    fn mcnemar_small_cases() {
        // b = 0, c = 6: 2 / 64.
        let pairs: Vec<(bool, bool)> = std::iter::repeat_n((false, true), 6)
            .chain(std::iter::repeat_n((true, true), 10))
            .collect();
        let m = mcnemar_exact(&pairs);
        assert_eq!((m.baseline_only, m.candidate_only), (0, 6));
        assert!((m.p_value - 2.0 / 64.0).abs() < 1e-12);
        assert_eq!(mcnemar_exact(&[(true, true), (false, false)]).p_value, 1.0);
        assert_eq!(mcnemar_exact(&[]).p_value, 1.0);
        // b = 1, c = 1: 1.
        assert_eq!(mcnemar_exact(&[(true, false), (false, true)]).p_value, 1.0);
    }

    #[test]
    fn non_finite_values_are_left_out() {
        let t = signed_rank(&[f64::NAN, 1.0, f64::INFINITY], SignedRankMethod::Auto);
        assert_eq!(t.n, 1);
        assert_eq!(hodges_lehmann(&[f64::NAN]), None);
    }
}
