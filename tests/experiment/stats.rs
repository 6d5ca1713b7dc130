//! The batch statistics against numbers that did not come from them: NIST's certified
//! values and printed t table, Newcombe's published Wilson intervals, and scipy /
//! numpy / statsmodels answers computed once and written here with their origin.

use twin::experiment::stats::{self, ColumnStats};

fn close(a: f64, b: f64, rel: f64, what: &str) {
    assert!(
        (a - b).abs() <= rel * b.abs().max(1e-12),
        "{what}: {a} against the reference {b}"
    );
}

#[test]
fn t_quantiles_match_scipy_and_the_nist_table() {
    // scipy 1.17.1, `scipy.stats.t.ppf(0.975, df)`; the NIST/SEMATECH e-Handbook's table
    // 1.3.6.7.2 prints the same to 3 decimals (12.706, 4.303, 3.182, 2.571, 2.228, 2.110,
    // 2.042, 1.984).
    let reference = [
        (1.0, 12.706204736174694),
        (2.0, 4.302652729749462),
        (3.0, 3.1824463052837078),
        (5.0, 2.5705818356363146),
        (10.0, 2.228138851986274),
        (17.0, 2.1098155778333156),
        (30.0, 2.0422724563012378),
        (100.0, 1.9839715185235518),
        (999.0, 1.9623414611334493),
    ];
    for (df, t) in reference {
        close(
            stats::t_quantile(0.975, df),
            t,
            1e-9,
            &format!("t(0.975, {df})"),
        );
    }
    // The normal quantile the Wilson interval uses (scipy.stats.norm.ppf(0.975)).
    close(
        stats::z_quantile(0.975),
        1.959963984540054,
        1e-12,
        "z(0.975)",
    );
    assert!(stats::t_quantile(0.975, 0.0).is_nan());
    assert!(stats::t_quantile(1.0, 5.0).is_nan());
}

#[test]
fn nist_strd_numerical_accuracy_sets_give_their_certified_values() {
    // NIST Statistical Reference Datasets, univariate summary statistics: NumAcc1
    // (certified mean 10000002, standard deviation 1), NumAcc3 and NumAcc4 (1001 values:
    // one 1000000.2 / 10000000.2, then 500 pairs of .1 and .3 around it; certified mean
    // the first value, standard deviation 0.1). They test digits lost to large means.
    let s = stats::describe(&[10000001.0, 10000003.0, 10000002.0]).unwrap();
    assert_eq!(s.mean, 10000002.0);
    close(s.std_dev, 1.0, 1e-12, "NumAcc1 sd");
    for base in [1000000.0, 10000000.0] {
        let mut v = vec![base + 0.2];
        for _ in 0..500 {
            v.push(base + 0.1);
            v.push(base + 0.3);
        }
        let s = stats::describe(&v).unwrap();
        assert_eq!(s.n, 1001);
        close(s.mean, base + 0.2, 1e-15, "NumAcc mean");
        // The inputs themselves carry a representation error of about 1e-9 at 1e7,
        // which bounds the digits any method can certify: 8 of them here.
        close(s.std_dev, 0.1, 1e-7, &format!("NumAcc sd at {base}"));
    }
}

#[test]
fn a_column_summary_matches_numpy_and_scipy() {
    // numpy 2.4.6 / scipy 1.17.1: a.mean(), a.std(ddof=1), np.percentile(a, 95),
    // scipy.stats.t.interval(0.95, n - 1, loc=mean, scale=scipy.stats.sem(a)).
    let a = [2.1, 3.4, 1.9, 5.6, 4.4, 3.3, 2.8, 3.9, 4.1, 2.5];
    let s = stats::describe(&a).unwrap();
    check(
        &s,
        10,
        3.4,
        1.1401754250991378,
        1.9,
        5.6,
        5.059999999999999,
        [2.5843676356372933, 4.2156323643627065],
    );
    let b = [
        0.12, -0.43, 0.88, 0.05, -0.21, 0.37, 1.42, -0.66, 0.09, 0.31, -0.02, 0.55, -0.18, 0.74,
        0.26, -0.39, 0.11, 0.93, -0.05, 0.47,
    ];
    let s = stats::describe(&b).unwrap();
    check(
        &s,
        20,
        0.21799999999999997,
        0.5112379196874149,
        -0.66,
        1.42,
        0.9545000000000003,
        [-0.021266711521860077, 0.45726671152186005],
    );
}

#[allow(clippy::too_many_arguments)]
fn check(
    s: &ColumnStats,
    n: usize,
    mean: f64,
    sd: f64,
    min: f64,
    max: f64,
    p95: f64,
    ci: [f64; 2],
) {
    assert_eq!(s.n, n);
    close(s.mean, mean, 1e-12, "mean");
    close(s.std_dev, sd, 1e-12, "sd");
    assert_eq!((s.min, s.max), (min, max));
    close(s.p95, p95, 1e-12, "p95");
    let got = s.mean_ci95.expect("an interval");
    close(got[0], ci[0], 1e-9, "ci low");
    close(got[1], ci[1], 1e-9, "ci high");
}

#[test]
fn empty_cells_are_left_out_and_one_value_has_no_interval() {
    assert_eq!(stats::describe(&[]), None);
    assert_eq!(stats::describe(&[f64::NAN, f64::INFINITY]), None);
    let s = stats::describe(&[f64::NAN, 4.0]).unwrap();
    assert_eq!((s.n, s.mean, s.std_dev, s.p95), (1, 4.0, 0.0, 4.0));
    assert_eq!(s.mean_ci95, None);
}

#[test]
fn wilson_intervals_match_newcombe_and_statsmodels() {
    // Newcombe (1998), "Two-sided confidence intervals for the single proportion",
    // Statistics in Medicine 17:857-872, table I, method 3 (score, no continuity
    // correction), to 4 decimals; full digits from statsmodels 0.15.0,
    // proportion_confint(k, n, alpha=0.05, method="wilson").
    let reference = [
        (
            81,
            263,
            [0.2552885198782742, 0.36620957698280004],
            [0.2553, 0.3662],
        ),
        (
            15,
            148,
            [0.06238639953073628, 0.16048724172330803],
            [0.0624, 0.1605],
        ),
        (0, 20, [0.0, 0.1611251580528194], [0.0, 0.1611]),
        (
            1,
            29,
            [0.006113214292762667, 0.17175521879320294],
            [0.0061, 0.1718],
        ),
        (18, 18, [0.8241207763533424, 1.0], [f64::NAN, f64::NAN]),
        (
            17,
            18,
            [0.7424269921812741, 0.990124809021697],
            [f64::NAN, f64::NAN],
        ),
        (
            500,
            1000,
            [0.4690696003681042, 0.5309303996318958],
            [f64::NAN, f64::NAN],
        ),
    ];
    for (k, n, full, printed) in reference {
        let r = stats::wilson(k, n).unwrap();
        assert_eq!(r.rate, k as f64 / n as f64);
        for i in 0..2 {
            let what = format!("{k}/{n} bound {i}");
            assert!((r.ci95[i] - full[i]).abs() < 1e-12, "{what}: {:?}", r.ci95);
            if printed[i].is_finite() {
                assert!(
                    (r.ci95[i] - printed[i]).abs() < 5e-5,
                    "{what}: {:?}",
                    r.ci95
                );
            }
        }
    }
    assert_eq!(stats::wilson(0, 0), None);
    assert_eq!(stats::wilson(3, 2), None);
}

#[test]
fn histograms_count_every_value_once() {
    let h = stats::histogram(&[0.0, 0.5, 1.0, 1.5, 2.0, 3.9, 4.0, f64::NAN], 4).unwrap();
    assert_eq!((h.lo, h.width), (0.0, 1.0));
    // 4.0 is the max: it belongs to the last bin, upper edge included.
    assert_eq!(h.counts, [2, 2, 1, 2]);
    assert_eq!(h.edges(3), [3.0, 4.0]);
    let same = stats::histogram(&[2.0, 2.0], 2).unwrap();
    assert_eq!(same.counts.iter().sum::<usize>(), 2);
    assert!(same.lo < 2.0 && same.lo + 2.0 * same.width > 2.0);
    assert_eq!(stats::histogram(&[], 3), None);
    assert_eq!(stats::histogram(&[1.0], 0), None);
}
