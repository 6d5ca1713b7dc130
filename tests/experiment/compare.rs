//! `twin compare` through the binary (two small runs of one protocol, their verdicts, the
//! refusals, `--fail-if-worse`), and its statistics against SciPy and brute force.
//!
//! Each batch here is 6 to 8 cycles with `--jobs 2` (a second or two in the dev profile);
//! everything else is asserted on their folders and copies of them.

use crate::util::{self, scratch};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Output;
use twin::experiment::paired::{self, SignedRankMethod};

fn s(p: &Path) -> &str {
    p.to_str().expect("a UTF-8 scratch path")
}

/// Runs `twin run` with `extra` into `out`, asserting success.
fn batch(out: &Path, extra: &[&str]) -> PathBuf {
    let mut args = vec!["run", "--jobs", "2", "--out", s(out)];
    args.extend_from_slice(extra);
    util::ok(&args);
    out.to_path_buf()
}

fn compare(baseline: &Path, candidate: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["compare", s(baseline), s(candidate), "--out", s(out)];
    args.extend_from_slice(extra);
    util::run(&args)
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let p = e.unwrap().path();
        if p.is_file() {
            std::fs::copy(&p, to.join(p.file_name().unwrap())).unwrap();
        }
    }
}

fn json(path: &Path) -> Value {
    serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap()
}

/// The verdict of each column of a compare.json, by column.
fn verdicts(v: &Value) -> Vec<(String, String)> {
    v["columns"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| {
            (
                c["column"].as_str().unwrap().to_string(),
                c["verdict"].as_str().unwrap().to_string(),
            )
        })
        .collect()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

const COLUMNS: [&str; 11] = [
    "zone1_err_x_mm",
    "zone1_err_y_mm",
    "zone1_err_rz_deg",
    "zone1_err_pos_mm",
    "zone2_err_x_mm",
    "zone2_err_y_mm",
    "zone2_err_pos_mm",
    "TA_s",
    "TC_s",
    "IN",
    "NC",
];

#[test]
fn compare_two_runs_of_the_same_arguments_finds_no_evidence_anywhere() {
    let dir = scratch("compare_same");
    let a = batch(&dir.join("A"), &["--cycles", "6"]);
    let b = batch(&dir.join("B"), &["--cycles", "6"]);
    let out = dir.join("out");
    let o = compare(&a, &b, &out, &["--fail-if-worse"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let stdout = String::from_utf8(o.stdout).unwrap();

    let v = json(&out.join("compare.json"));
    let cols: Vec<String> = verdicts(&v).into_iter().map(|(c, _)| c).collect();
    assert_eq!(cols, COLUMNS);
    for (column, verdict) in verdicts(&v) {
        assert_eq!(verdict, "no_evidence", "{column}");
    }
    for c in v["columns"].as_array().unwrap() {
        assert_eq!(c["pairs"], 6, "{}", c["column"]);
        assert_eq!(c["left_out"], 0);
        let r = &c["result"];
        match r["kind"].as_str().unwrap() {
            "continuous" => {
                assert_eq!(r["signed_rank"]["p_value"], 1.0);
                assert_eq!(r["signed_rank"]["zeros"], 6);
                assert_eq!(r["median_difference"]["estimate"], 0.0);
                assert_eq!(r["median_difference"]["ci"], serde_json::json!([0.0, 0.0]));
                assert_eq!(r["baseline"], r["candidate"]);
            }
            "rate" => {
                assert_eq!(r["mcnemar"]["p_value"], 1.0);
                assert_eq!(r["baseline"], r["candidate"]);
            }
            k => panic!("kind {k}"),
        }
    }
    let html = std::fs::read_to_string(out.join("compare.html")).unwrap();
    for (name, text) in [("stdout", &stdout), ("html", &html)] {
        let tokens: Vec<&str> = text.split(|c: char| !c.is_alphanumeric()).collect();
        assert!(
            !tokens.contains(&"NaN") && !tokens.contains(&"inf"),
            "{name}"
        );
        assert!(
            !text.contains("worse\n") && !text.contains(">worse<"),
            "{name}"
        );
    }
    assert!(
        !std::fs::read_to_string(out.join("compare.json"))
            .unwrap()
            .contains("null")
    );
    assert_eq!(
        html.matches("<svg").count(),
        9,
        "one scatter per numeric column"
    );
    assert!(stdout.contains("no evidence") && stdout.contains("compare.html"));
    assert!(stdout.contains("differ in: nothing"));

    // Deterministic: the same comparison again gives the same bytes.
    let again = dir.join("again");
    assert_eq!(compare(&a, &b, &again, &[]).status.code(), Some(0));
    for f in ["compare.json", "compare.html"] {
        assert_eq!(
            std::fs::read(out.join(f)).unwrap(),
            std::fs::read(again.join(f)).unwrap(),
            "{f}"
        );
    }

    // A candidate of another model and a recognizer field a later version may write: what
    // is compared may differ, and is named.
    let c = dir.join("C");
    copy_dir(&b, &c);
    let manifest = std::fs::read_to_string(c.join("manifest.json")).unwrap();
    let edited = manifest.replace("model=builtin", "model=0123456789abcdef recognizer=opencv");
    assert_ne!(manifest, edited);
    std::fs::write(c.join("manifest.json"), edited).unwrap();
    let o = compare(&a, &c, &dir.join("out_c"), &[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let stdout = String::from_utf8(o.stdout).unwrap();
    assert!(stdout.contains("differ in: model: baseline builtin, candidate 0123456789abcdef"));
    assert!(stdout.contains("differ in: recognizer: baseline (none), candidate opencv"));
}

/// Rewrites the zone-1 and zone-2 error columns of `dir/table1.csv` with each error's
/// magnitude doubled plus 0.05 mm (its sign kept): a synthetic degraded candidate, since
/// a really degraded eye (a recognizer plug-in) is not available to these tests. Every
/// other column is left as the run wrote it.
fn degrade_errors(dir: &Path) {
    let path = dir.join("table1.csv");
    let mut reader = csv::Reader::from_path(&path).unwrap();
    let header = reader.headers().unwrap().clone();
    let degraded = [
        "zone1_err_x_mm",
        "zone1_err_y_mm",
        "zone2_err_x_mm",
        "zone2_err_y_mm",
    ];
    let mut writer = csv::Writer::from_writer(Vec::new());
    writer.write_record(&header).unwrap();
    for rec in reader.records() {
        let rec = rec.unwrap();
        let fields: Vec<String> = rec
            .iter()
            .zip(header.iter())
            .map(|(v, h)| match v.parse::<f64>() {
                Ok(e) if degraded.contains(&h) => {
                    format!("{:.3}", e.signum() * (2.0 * e.abs() + 0.05))
                }
                _ => v.to_string(),
            })
            .collect();
        writer.write_record(&fields).unwrap();
    }
    std::fs::write(&path, writer.into_inner().unwrap()).unwrap();
}

#[test]
fn a_degraded_candidate_is_worse_on_the_position_columns_and_fails_the_ci_gate() {
    let dir = scratch("compare_worse");
    let a = batch(&dir.join("A"), &["--cycles", "8"]);
    let b = dir.join("B");
    copy_dir(&a, &b);
    degrade_errors(&b);

    let out = dir.join("out");
    let o = compare(&a, &b, &out, &[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let v = json(&out.join("compare.json"));
    for (column, verdict) in verdicts(&v) {
        let expected = if column.contains("_err_") && !column.ends_with("_deg") {
            "worse"
        } else {
            "no_evidence"
        };
        assert_eq!(verdict, expected, "{column}");
    }
    let gate = compare(&a, &b, &dir.join("out_gate"), &["--fail-if-worse"]);
    assert_eq!(gate.status.code(), Some(1), "{}", stderr(&gate));
    assert!(
        stderr(&gate).contains("zone2_err_pos_mm"),
        "{}",
        stderr(&gate)
    );
    let stdout = String::from_utf8(gate.stdout).unwrap();
    assert!(
        stdout
            .lines()
            .any(|l| l.starts_with("zone1_err_pos_mm") && l.ends_with("worse"))
    );

    // The other way round the candidate is the better one, and the gate passes.
    let back = compare(&b, &a, &dir.join("out_back"), &["--fail-if-worse"]);
    assert_eq!(back.status.code(), Some(0), "{}", stderr(&back));
    let v_back = json(&dir.join("out_back/compare.json"));
    for (column, verdict) in verdicts(&v_back) {
        if column.contains("_err_") && !column.ends_with("_deg") {
            assert_eq!(verdict, "better", "{column}");
        }
    }

    // The zone-2 position column's p-value and median difference, from the two
    // table1.csv files, by SciPy (differences rounded as twin rounds them).
    let script = r#"
import csv, json, sys
import numpy as np
from scipy.stats import wilcoxon
def col(path):
    with open(path, newline="") as f:
        return {int(r["cycle"]): np.hypot(float(r["zone2_err_x_mm"]), float(r["zone2_err_y_mm"]))
                for r in csv.DictReader(f) if r["zone2_err_x_mm"]}
a, b = col(sys.argv[1]), col(sys.argv[2])
d = np.array([round((b[k] - a[k]) / 1e-9) * 1e-9 for k in sorted(a) if k in b])
res = wilcoxon(d, zero_method="wilcox", correction=True, method="auto")
w = np.add.outer(d, d)[np.triu_indices(len(d))] / 2
print(json.dumps({"p": float(res.pvalue), "hl": float(np.median(w)), "n": len(d)}))
"#;
    let sp: Value = util::python_json(
        script,
        &[
            a.join("table1.csv").as_os_str(),
            b.join("table1.csv").as_os_str(),
        ],
    );
    let z2 = v["columns"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["column"] == "zone2_err_pos_mm")
        .unwrap();
    assert_eq!(z2["pairs"], sp["n"]);
    let p = z2["result"]["signed_rank"]["p_value"].as_f64().unwrap();
    let hl = z2["result"]["median_difference"]["estimate"]
        .as_f64()
        .unwrap();
    assert!((p - sp["p"].as_f64().unwrap()).abs() < 1e-12, "{p} {sp}");
    assert!((hl - sp["hl"].as_f64().unwrap()).abs() < 1e-9, "{hl} {sp}");
}

#[test]
fn runs_of_other_protocols_seeds_or_unmerged_shards_are_refused() {
    let dir = scratch("compare_refused");
    let chapter = batch(&dir.join("chapter"), &["--protocol", "chapter:6"]);
    let random = batch(&dir.join("random"), &["--protocol", "random:6"]);
    let seed2 = batch(
        &dir.join("seed2"),
        &["--protocol", "chapter:6", "--seed", "2"],
    );
    let part = batch(
        &dir.join("part"),
        &["--protocol", "chapter:6", "--shard", "1/2"],
    );
    let out = dir.join("out");

    let o = compare(&chapter, &random, &out, &[]);
    assert_eq!(o.status.code(), Some(2));
    let fingerprint = |d: &Path| {
        let m = json(&d.join("manifest.json"));
        let args = m["arguments"].as_str().unwrap().to_string();
        args.split_whitespace()
            .find_map(|t| t.strip_prefix("protocol="))
            .unwrap()
            .to_string()
    };
    let e = stderr(&o);
    assert!(e.contains("protocol"), "{e}");
    assert!(
        e.contains(&fingerprint(&chapter)) && e.contains(&fingerprint(&random)),
        "{e}"
    );

    let o = compare(&chapter, &seed2, &out, &[]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("seed differs (baseline 1, candidate 2)"),
        "{}",
        stderr(&o)
    );

    let o = compare(&chapter, &part, &out, &[]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(e.contains("shard 1/2") && e.contains("twin merge"), "{e}");

    // No folder, no table1.csv, a damaged one: each named.
    let missing = dir.join("missing");
    let o = compare(&chapter, &missing, &out, &[]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains(s(&missing.join("manifest.json"))),
        "{}",
        stderr(&o)
    );
    let no_table = dir.join("no_table");
    std::fs::create_dir_all(&no_table).unwrap();
    std::fs::copy(
        chapter.join("manifest.json"),
        no_table.join("manifest.json"),
    )
    .unwrap();
    let o = compare(&chapter, &no_table, &out, &[]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains(s(&no_table.join("table1.csv"))),
        "{}",
        stderr(&o)
    );
    let damaged = dir.join("damaged");
    copy_dir(&chapter, &damaged);
    let csv = std::fs::read_to_string(damaged.join("table1.csv")).unwrap();
    std::fs::write(
        damaged.join("table1.csv"),
        csv.replacen(",Y,S,", ",Q,S,", 1),
    )
    .unwrap();
    let o = compare(&chapter, &damaged, &out, &[]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(
        e.contains(s(&damaged.join("table1.csv"))) && e.contains("IN"),
        "{e}"
    );
    let cut = dir.join("cut");
    copy_dir(&chapter, &cut);
    let short: String = csv.lines().take(4).map(|l| format!("{l}\n")).collect();
    std::fs::write(cut.join("table1.csv"), short).unwrap();
    let o = compare(&chapter, &cut, &out, &[]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("incomplete"), "{}", stderr(&o));
    assert!(
        !out.join("compare.json").exists(),
        "a refused comparison wrote its outputs"
    );
}

/// Differences of the scipy check: no ties, ties, zeros, small and large.
fn cases() -> Vec<Vec<f64>> {
    let wave = |n: usize, step: f64| -> Vec<f64> {
        (1..=n)
            .map(|i| {
                let x = (i as f64 * 0.7331).sin() * 2.0 + 0.3;
                (x / step).round() * step
            })
            .collect()
    };
    vec![
        vec![0.3, -1.2, 2.2, 0.7, -0.1, 1.9, 3.3, -2.8, 0.9, 1.4],
        wave(20, 1e-6),
        wave(45, 1e-6),
        // Ties and zeros, 12 pairs: SciPy's exhaustive permutation test.
        vec![0.0, 1.0, -1.0, 2.0, 2.0, 0.0, 3.0, -3.0, 3.0, 4.0, 5.0, 0.5],
        // Ties, 30 pairs: the normal approximation with the tie term.
        wave(30, 0.5),
        // No ties, 60 pairs: over 50, the normal approximation.
        wave(60, 1e-6),
        // Every difference of one sign.
        (1..=9).map(|i| i as f64 * 0.1).collect(),
    ]
}

#[test]
fn signed_rank_p_values_match_scipy_exact_asymptotic_and_auto() {
    let script = r#"
import json, sys
import numpy as np
from scipy.stats import wilcoxon
out = []
for d in json.loads(sys.argv[1]):
    d = np.array(d)
    nz = d[d != 0]
    untied = len(np.unique(np.abs(nz))) == len(nz) and len(nz) == len(d)
    row = {}
    for method in ["auto", "asymptotic"] + (["exact"] if untied else []):
        r = wilcoxon(d, zero_method="wilcox", correction=True, method=method)
        row[method] = float(r.pvalue)
    row["statistic"] = float(wilcoxon(d, zero_method="wilcox", method="asymptotic").statistic)
    out.append(row)
print(json.dumps(out))
"#;
    let cases = cases();
    let arg = serde_json::to_string(&cases).unwrap();
    let scipy: Vec<Value> = util::python_json(script, &[std::ffi::OsStr::new(&arg)]);
    let mut checked = 0;
    for (d, sp) in cases.iter().zip(&scipy) {
        for (name, method) in [
            ("auto", SignedRankMethod::Auto),
            ("asymptotic", SignedRankMethod::Asymptotic),
            ("exact", SignedRankMethod::Exact),
        ] {
            let Some(expected) = sp[name].as_f64() else {
                continue;
            };
            let t = paired::signed_rank(d, method);
            let tol = 1e-12 + 1e-9 * expected;
            assert!(
                (t.p_value - expected).abs() < tol,
                "n = {} {name}: twin {} scipy {expected}",
                d.len(),
                t.p_value
            );
            assert_eq!(
                t.r_plus.min(t.r_minus),
                sp["statistic"].as_f64().unwrap(),
                "n = {}",
                d.len()
            );
            checked += 1;
        }
    }
    assert_eq!(
        checked,
        2 * cases.len() + 5,
        "every case and mode was checked"
    );
}

/// Every sign pattern of ranks 1..n: the smallest x with P(T+ <= x) >= 0.025, plus 1 (the
/// interval's k), at least 1.
fn brute_force_k(n: usize) -> usize {
    let m = n * (n + 1) / 2;
    let mut counts = vec![0u64; m + 1];
    for mask in 0u64..1 << n {
        let t: usize = (0..n).filter(|i| mask >> i & 1 == 1).map(|i| i + 1).sum();
        counts[t] += 1;
    }
    let total = (1u64 << n) as f64;
    let mut cdf = 0.0;
    for (x, c) in counts.iter().enumerate() {
        cdf += *c as f64 / total;
        if cdf >= 0.025 {
            return x.max(1);
        }
    }
    m
}

#[test]
fn hodges_lehmann_and_its_interval_match_brute_force_and_numpy() {
    // The textbook critical values (two-sided 0.05): n = 10: 8, n = 14: 21; k = c + 1.
    assert_eq!(brute_force_k(10), 9);
    assert_eq!(brute_force_k(14), 22);
    let script = r#"
import json, sys
import numpy as np
out = []
for d in json.loads(sys.argv[1]):
    d = np.array(d)
    w = np.sort(np.add.outer(d, d)[np.triu_indices(len(d))] / 2)
    out.append({"median": float(np.median(w)), "walsh": w.tolist() if len(w) < 2000 else None,
                "m": len(w)})
print(json.dumps(out))
"#;
    let mut cases = cases();
    // 1500 differences: over 2^20 Walsh averages, selected by bisection, not sorted.
    cases.push(
        (0..1500)
            .map(|i| ((i * 7919 % 1009) as f64 - 400.0) / 1000.0)
            .collect(),
    );
    let arg = serde_json::to_string(&cases).unwrap();
    let np: Vec<Value> = util::python_json(script, &[std::ffi::OsStr::new(&arg)]);
    for (d, reference) in cases.iter().zip(&np) {
        let n = d.len();
        let h = paired::hodges_lehmann(d).unwrap();
        let median = reference["median"].as_f64().unwrap();
        assert!(
            (h.estimate - median).abs() < 1e-12,
            "n = {n}: {} {median}",
            h.estimate
        );
        assert_eq!(reference["m"], n * (n + 1) / 2);
        if n <= 14 {
            assert_eq!(h.k, brute_force_k(n), "n = {n}");
        }
        if let Some(w) = reference["walsh"].as_array() {
            let w: Vec<f64> = w.iter().map(|x| x.as_f64().unwrap()).collect();
            assert_eq!(h.ci, [w[h.k - 1], w[w.len() - h.k]], "n = {n}");
        }
        assert!(h.ci[0] <= h.estimate && h.estimate <= h.ci[1]);
        if n >= 6 {
            assert!(h.confidence >= 0.95 - 1e-3, "n = {n}: {}", h.confidence);
        }
    }
}

#[test]
fn mcnemar_matches_scipy_binomtest() {
    let cases: [(usize, usize); 6] = [(0, 6), (1, 7), (3, 4), (10, 2), (0, 0), (25, 40)];
    let script = r#"
import json, sys
from scipy.stats import binomtest
print(json.dumps([1.0 if b + c == 0 else binomtest(min(b, c), b + c, 0.5).pvalue
                  for b, c in json.loads(sys.argv[1])]))
"#;
    let arg = serde_json::to_string(&cases).unwrap();
    let scipy: Vec<f64> = util::python_json(script, &[std::ffi::OsStr::new(&arg)]);
    for (&(b, c), expected) in cases.iter().zip(scipy) {
        let pairs: Vec<(bool, bool)> = std::iter::repeat_n((true, false), b)
            .chain(std::iter::repeat_n((false, true), c))
            .chain(std::iter::repeat_n((true, true), 5))
            .collect();
        let m = paired::mcnemar_exact(&pairs);
        assert_eq!((m.baseline_only, m.candidate_only), (b, c));
        assert!(
            (m.p_value - expected).abs() < 1e-12,
            "b {b} c {c}: {} {expected}",
            m.p_value
        );
    }
}
