//! Statistics of a large batch, pure functions on numbers: a column's mean, standard
//! deviation, min / max, 95th percentile and the 95% confidence interval of its mean;
//! a success rate with its Wilson score interval; a histogram.
//!
//! Choices, so that a reader can reproduce every figure:
//! - the standard deviation is the sample one (divisor n - 1);
//! - the interval of the mean is Student's t: mean +- t(0.975, n - 1) s / sqrt(n), with
//!   the t quantile from `statrs` (it assumes the mean is near normal, which holds for
//!   the sizes a batch has; for n < 2 there is none);
//! - percentiles interpolate linearly between closest ranks (Hyndman and Fan's type 7,
//!   the default of numpy, R and Excel's PERCENTILE.INC);
//! - a rate's interval is Wilson's score interval (Wilson 1927), which stays inside
//!   [0, 1] and keeps its coverage at 0/n and n/n, where the normal one collapses.

use serde::Serialize;
use statrs::distribution::{ContinuousCDF, Normal, StudentsT};

/// The confidence level of every interval here.
pub const CONFIDENCE: f64 = 0.95;

/// One column of a batch, summarised.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ColumnStats {
    /// How many values (the finite ones given).
    pub n: usize,
    /// The mean.
    pub mean: f64,
    /// The sample standard deviation (divisor n - 1; 0 for one value).
    pub std_dev: f64,
    /// The smallest value.
    pub min: f64,
    /// The largest value.
    pub max: f64,
    /// The 95th percentile (linear between closest ranks).
    pub p95: f64,
    /// The 95% confidence interval of the mean, Student's t (`None` below 2 values).
    pub mean_ci95: Option<[f64; 2]>,
}

/// Summarises the finite values of `values` (NaN and infinities, a column's empty cells,
/// are left out); `None` when there is none.
pub fn describe(values: &[f64]) -> Option<ColumnStats> {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    let mean = neumaier_sum(v.iter().copied()) / n as f64;
    // Corrected two-pass variance (Chan, Golub and LeVeque): the second sum takes away
    // the rounding the mean left, so that 10^7 + 0.1 steps keep their digits.
    let (ss, s) = v.iter().fold((0.0, 0.0), |(ss, s), &x| {
        let d = x - mean;
        (ss + d * d, s + d)
    });
    let var = if n > 1 {
        ((ss - s * s / n as f64) / (n - 1) as f64).max(0.0)
    } else {
        0.0
    };
    let std_dev = var.sqrt();
    let mean_ci95 = (n > 1).then(|| {
        let half = t_quantile(0.5 + CONFIDENCE / 2.0, (n - 1) as f64) * std_dev / (n as f64).sqrt();
        [mean - half, mean + half]
    });
    Some(ColumnStats {
        n,
        mean,
        std_dev,
        min: v[0],
        max: v[n - 1],
        p95: percentile_sorted(&v, 95.0),
        mean_ci95,
    })
}

/// The `p`-th percentile (0 to 100) of ascending `sorted` values, linear between closest
/// ranks (type 7); NaN when empty.
pub fn percentile_sorted(sorted: &[f64], p: f64) -> f64 {
    match sorted.len() {
        0 => f64::NAN,
        1 => sorted[0],
        n => {
            let h = (n - 1) as f64 * (p / 100.0).clamp(0.0, 1.0);
            let lo = h.floor() as usize;
            let hi = (lo + 1).min(n - 1);
            sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
        }
    }
}

/// The `p` quantile of Student's t distribution with `df` degrees of freedom (`statrs`).
/// NaN for `df` <= 0 or `p` outside (0, 1).
pub fn t_quantile(p: f64, df: f64) -> f64 {
    match StudentsT::new(0.0, 1.0, df) {
        Ok(t) if p > 0.0 && p < 1.0 => t.inverse_cdf(p),
        _ => f64::NAN,
    }
}

/// The `p` quantile of the standard normal distribution (`statrs`).
pub fn z_quantile(p: f64) -> f64 {
    match Normal::new(0.0, 1.0) {
        Ok(n) if p > 0.0 && p < 1.0 => n.inverse_cdf(p),
        _ => f64::NAN,
    }
}

fn neumaier_sum(values: impl Iterator<Item = f64>) -> f64 {
    let (mut sum, mut c) = (0.0f64, 0.0f64);
    for x in values {
        let t = sum + x;
        c += if sum.abs() >= x.abs() {
            (sum - t) + x
        } else {
            (x - t) + sum
        };
        sum = t;
    }
    sum + c
}

/// A success rate with its 95% Wilson score interval.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Rate {
    /// How many succeeded.
    pub successes: usize,
    /// Out of how many.
    pub n: usize,
    /// successes / n.
    pub rate: f64,
    /// The 95% Wilson score interval of the rate.
    pub ci95: [f64; 2],
}

/// The rate of `successes` out of `n` with its Wilson interval; `None` when `n` is 0 or
/// `successes` exceeds it.
pub fn wilson(successes: usize, n: usize) -> Option<Rate> {
    if n == 0 || successes > n {
        return None;
    }
    let z = z_quantile(0.5 + CONFIDENCE / 2.0);
    let nf = n as f64;
    let p = successes as f64 / nf;
    let z2n = z * z / nf;
    let centre = (p + z2n / 2.0) / (1.0 + z2n);
    let half = z / (1.0 + z2n) * (p * (1.0 - p) / nf + z2n / (4.0 * nf)).sqrt();
    // At 0/n and n/n one bound is exactly 0 or 1; rounding must not put it past.
    let lo = if successes == 0 {
        0.0
    } else {
        (centre - half).max(0.0)
    };
    let hi = if successes == n {
        1.0
    } else {
        (centre + half).min(1.0)
    };
    Some(Rate {
        successes,
        n,
        rate: p,
        ci95: [lo, hi],
    })
}

/// Counts of values in equal-width bins.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Bins {
    /// The lower edge of the first bin.
    pub lo: f64,
    /// The width of every bin.
    pub width: f64,
    /// How many values fall in each bin (the last bin includes its upper edge).
    pub counts: Vec<usize>,
}

impl Bins {
    /// The lower and upper edge of bin `i`.
    pub fn edges(&self, i: usize) -> [f64; 2] {
        let lo = self.lo + self.width * i as f64;
        [lo, lo + self.width]
    }
}

/// A histogram of the finite values of `values` in `bins` equal bins from their min to
/// their max (one bin of width 1 around them when all are equal); `None` without values
/// or bins.
pub fn histogram(values: &[f64], bins: usize) -> Option<Bins> {
    let v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() || bins == 0 {
        return None;
    }
    let min = v.iter().copied().fold(f64::INFINITY, f64::min);
    let max = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let (lo, width) = if max > min {
        (min, (max - min) / bins as f64)
    } else {
        (min - 0.5, 1.0 / bins as f64)
    };
    let mut counts = vec![0; bins];
    for x in v {
        let i = (((x - lo) / width).floor() as usize).min(bins - 1);
        counts[i] += 1;
    }
    Some(Bins { lo, width, counts })
}

/// The statistics of a batch's records: per error and time column its [`ColumnStats`], and the
/// insertion (IN) and recognition (NC) rates with Wilson intervals.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BatchStats {
    /// How many cycles.
    pub cycles: usize,
    /// Per column (named as in `table1.csv`): its summary, `None` without values.
    pub columns: Vec<(&'static str, Option<ColumnStats>)>,
    /// Per rate (`IN`, `NC`): the rate over all cycles.
    pub rates: Vec<(&'static str, Option<Rate>)>,
}

/// The columns [`batch`] summarises, as `table1.csv` names them, with how to read each.
type Column = (&'static str, fn(&super::CycleRecord) -> Option<f64>);
const COLUMNS: [Column; 7] = [
    ("TC_s", |r| r.tc_s),
    ("TA_s", |r| r.ta_s),
    ("zone1_err_x_mm", |r| {
        r.zone1.as_ref().map(|z| z.error_mm[0])
    }),
    ("zone1_err_y_mm", |r| {
        r.zone1.as_ref().map(|z| z.error_mm[1])
    }),
    ("zone1_err_rz_deg", |r| {
        r.zone1.as_ref().and_then(|z| z.error_deg)
    }),
    ("zone2_err_x_mm", |r| {
        r.zone2.as_ref().map(|z| z.error_mm[0])
    }),
    ("zone2_err_y_mm", |r| {
        r.zone2.as_ref().map(|z| z.error_mm[1])
    }),
];

/// The statistics of `records` (missing values are left out of their column).
pub fn batch(records: &[super::CycleRecord]) -> BatchStats {
    let columns = COLUMNS
        .iter()
        .map(|(name, get)| {
            let v: Vec<f64> = records.iter().filter_map(get).collect();
            (*name, describe(&v))
        })
        .collect();
    let count = |f: fn(&super::CycleRecord) -> bool| records.iter().filter(|r| f(r)).count();
    let rates = vec![
        ("IN", wilson(count(|r| r.inserted), records.len())),
        ("NC", wilson(count(|r| r.nc), records.len())),
    ];
    BatchStats {
        cycles: records.len(),
        columns,
        rates,
    }
}

impl BatchStats {
    /// The statistics as text for a terminal: one line per column and rate.
    pub fn text(&self) -> String {
        use std::fmt::Write as _;
        let mut out = format!(
            "Statistics of the {} cycles (sd: sample; 95% CI of the mean: Student's t; \
             rates: Wilson score interval; p95: linear between closest ranks)\n",
            self.cycles
        );
        let _ = writeln!(
            out,
            "  {:<17} {:>5} {:>9} {:>8} {:>9} {:>9} {:>9}  {:<21}",
            "column", "n", "mean", "sd", "min", "max", "p95", "95% CI of the mean"
        );
        for (name, s) in &self.columns {
            match s {
                Some(s) => {
                    let ci = s
                        .mean_ci95
                        .map_or("-".to_string(), |[lo, hi]| format!("[{lo:.3}, {hi:.3}]"));
                    let _ = writeln!(
                        out,
                        "  {name:<17} {:>5} {:>9.3} {:>8.3} {:>9.3} {:>9.3} {:>9.3}  {ci}",
                        s.n, s.mean, s.std_dev, s.min, s.max, s.p95
                    );
                }
                None => {
                    let _ = writeln!(out, "  {name:<17} {:>5}", 0);
                }
            }
        }
        for (name, r) in &self.rates {
            if let Some(r) = r {
                let _ = writeln!(
                    out,
                    "  {name:<17} {}/{} = {:.1}%, 95% Wilson [{:.1}%, {:.1}%]",
                    r.successes,
                    r.n,
                    r.rate * 100.0,
                    r.ci95[0] * 100.0,
                    r.ci95[1] * 100.0
                );
            }
        }
        out
    }
}
