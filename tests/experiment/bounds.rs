//! `twin run --bounds` as CI runs it: the real binary on 3-cycle batches, its exit code,
//! its lines and its junit.xml as a JUnit reader (Python's junitparser) takes it. A bad
//! spec or file stops before any cycle.

use crate::util::{self, scratch};
use std::path::Path;
use std::process::Output;

/// What junitparser reads of a JUnit file: the totals, and per suite its counts,
/// properties and cases (name, classname, passed, each result's kind, message and type).
const READ_JUNIT: &str = r#"
import json, sys
from junitparser import JUnitXml
xml = JUnitXml.fromfile(sys.argv[1])
suites = []
for suite in xml:
    cases = []
    for case in suite:
        cases.append({
            "name": case.name,
            "classname": case.classname,
            "passed": case.is_passed,
            "results": [[type(r).__name__, r.message, r.type] for r in case.result],
        })
    suites.append({
        "name": suite.name,
        "tests": suite.tests,
        "failures": suite.failures,
        "errors": suite.errors,
        "properties": {p.name: p.value for p in suite.properties()},
        "cases": cases,
    })
print(json.dumps({"tests": xml.tests, "failures": xml.failures, "errors": xml.errors, "suites": suites}))
"#;

#[derive(serde::Deserialize, Debug)]
struct Junit {
    tests: usize,
    failures: usize,
    errors: usize,
    suites: Vec<Suite>,
}

#[derive(serde::Deserialize, Debug)]
struct Suite {
    name: String,
    tests: usize,
    failures: usize,
    errors: usize,
    properties: std::collections::BTreeMap<String, String>,
    cases: Vec<Case>,
}

#[derive(serde::Deserialize, Debug)]
struct Case {
    name: String,
    classname: String,
    passed: bool,
    results: Vec<[Option<String>; 3]>,
}

fn read_junit(path: &Path) -> Junit {
    util::python_json(READ_JUNIT, &[path.as_os_str()])
}

/// `twin run` on the chapter's first 3 cycles into `out`, with `extra` arguments.
fn run3(out: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "run",
        "--cycles",
        "3",
        "--jobs",
        "2",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    util::run(&args)
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// The bound lines `twin run` printed: (name, held).
fn bound_lines(stdout: &str) -> Vec<(String, bool)> {
    let block = stdout
        .split("Bounds on the 3 cycles:\n")
        .nth(1)
        .unwrap_or_else(|| panic!("no bounds block: {stdout}"));
    block
        .lines()
        .take_while(|l| l.starts_with("  "))
        .map(|l| {
            let name = l.trim().split("  ").next().unwrap().to_string();
            assert!(l.ends_with("held") || l.ends_with("BROKEN"), "{l}");
            (name, l.ends_with("held"))
        })
        .collect()
}

#[test]
fn bounds_a_passing_batch_exits_0_with_a_junit_of_passed_cases() {
    let out = scratch("bounds-pass").join("run");
    let run = run3(
        &out,
        &[
            "--bounds",
            "pos_max_mm=3,angle_max_deg=9,nc_min=1.0,in_min=1.0",
        ],
    );
    let stdout = text(&run.stdout);
    assert_eq!(run.status.code(), Some(0), "{stdout}{}", text(&run.stderr));
    let names = [
        "pos_max_mm (zone 1)",
        "pos_max_mm (zone 2)",
        "angle_max_deg",
        "nc_min",
        "in_min",
    ];
    let lines = bound_lines(&stdout);
    assert_eq!(
        lines,
        names.map(|n| (n.to_string(), true)).to_vec(),
        "{stdout}"
    );
    assert!(stdout.contains("bounds: 5 held, 0 BROKEN"), "{stdout}");
    // After the normal summary.
    assert!(stdout.find("Summary of 3 cycles") < stdout.find("Bounds on the 3 cycles"));

    let junit = read_junit(&out.join("junit.xml"));
    assert_eq!((junit.tests, junit.failures, junit.errors), (5, 0, 0));
    assert_eq!(junit.suites.len(), 1);
    let suite = &junit.suites[0];
    assert_eq!(suite.name, "bounds");
    assert_eq!((suite.tests, suite.failures, suite.errors), (5, 0, 0));
    assert_eq!(
        suite.properties.get("cycles").map(String::as_str),
        Some("3")
    );
    let cases: Vec<(&str, &str, bool)> = suite
        .cases
        .iter()
        .map(|c| (c.name.as_str(), c.classname.as_str(), c.passed))
        .collect();
    assert_eq!(cases, names.map(|n| (n, "twin.bounds", true)).to_vec());
}

#[test]
fn bounds_a_failing_batch_exits_1_with_its_failures_in_junit() {
    let dir = scratch("bounds-fail");
    // A file: a bound no batch of the cell meets, one it does.
    let file = dir.join("ci-bounds.toml");
    std::fs::write(
        &file,
        "# CI's bounds\nzone2_pos_max_mm = 0.001\nin_min = 1\ntc_mean_s = 0.5\n",
    )
    .unwrap();
    let out = dir.join("run");
    let run = run3(&out, &["--bounds", file.to_str().unwrap()]);
    let stdout = text(&run.stdout);
    assert_eq!(run.status.code(), Some(1), "{stdout}{}", text(&run.stderr));
    assert_eq!(
        bound_lines(&stdout),
        vec![
            ("zone2_pos_max_mm".to_string(), false),
            ("in_min".to_string(), true),
            ("tc_mean_s".to_string(), false),
        ],
        "{stdout}"
    );
    assert!(stdout.contains("bounds: 1 held, 2 BROKEN"), "{stdout}");
    // The batch's outputs are all written all the same.
    assert!(out.join("table1.csv").is_file() && out.join("report.html").is_file());

    let junit = read_junit(&out.join("junit.xml"));
    assert_eq!((junit.tests, junit.failures, junit.errors), (3, 2, 0));
    let suite = &junit.suites[0];
    assert_eq!((suite.tests, suite.failures), (3, 2));
    let broken = &suite.cases[0];
    assert_eq!(broken.name, "zone2_pos_max_mm");
    assert!(!broken.passed);
    let [kind, message, kind_of] = &broken.results[0];
    assert_eq!(kind.as_deref(), Some("Failure"));
    let message = message.as_deref().unwrap_or("");
    assert!(
        message.starts_with("zone2_pos_max_mm: measured ") && message.ends_with("limit <= 0.001"),
        "{message}"
    );
    assert_eq!(kind_of.as_deref(), Some("broken"));
    assert!(suite.cases[1].passed && suite.cases[1].results.is_empty());
    assert!(!suite.cases[2].passed);

    // The same batch, another --jobs: the same bytes (no time, no host in the file).
    let again = dir.join("again");
    let mut args = vec!["run", "--cycles", "3", "--jobs", "1", "--out"];
    args.push(again.to_str().unwrap());
    args.extend(["--bounds", file.to_str().unwrap()]);
    assert_eq!(util::run(&args).status.code(), Some(1));
    assert_eq!(
        std::fs::read(out.join("junit.xml")).unwrap(),
        std::fs::read(again.join("junit.xml")).unwrap()
    );
}

#[test]
fn bounds_that_cannot_be_used_exit_2_before_the_batch() {
    let dir = scratch("bounds-bad");
    let bad_file = dir.join("bad.toml");
    std::fs::write(&bad_file, "in_min = 1\npos_max_mm = 3\nbogus_p95_mm = 1\n").unwrap();
    let bad_file = bad_file.to_str().unwrap();
    let cases: [(&str, &[&str]); 7] = [
        (
            "pos_mx_mm=3",
            &["unknown bound `pos_mx_mm`", "pos_max_mm", "nc_min"],
        ),
        (
            "pos_max_mm=three",
            &["`pos_max_mm`", "`three` is not a number"],
        ),
        ("in_min=1,in_min=0.9", &["`in_min` is given twice"]),
        ("nc_min=1.5", &["`nc_min`", "[0, 1]"]),
        ("tc_max_s=-2", &["`tc_max_s`", "0 or more"]),
        (
            "missing-bounds.toml",
            &["missing-bounds.toml", "no such file"],
        ),
        (bad_file, &[":3: unknown bound `bogus_p95_mm`", "bad.toml"]),
    ];
    for (spec, says) in cases {
        let out = dir.join("run");
        let run = run3(&out, &["--bounds", spec]);
        let stderr = text(&run.stderr);
        assert_eq!(run.status.code(), Some(2), "{spec}: {stderr}");
        for s in says {
            assert!(stderr.contains(s), "{spec}: {stderr} should say {s}");
        }
        assert_eq!(stderr.lines().count(), 1, "{stderr}");
        assert!(!out.join("table1.csv").exists(), "{spec}: a batch ran");
        assert!(!out.exists(), "{spec}: the output folder was made");
    }
}

#[test]
fn bounds_are_refused_on_a_shard() {
    let out = scratch("bounds-shard").join("run");
    let run = run3(&out, &["--shard", "1/2", "--bounds", "in_min=1"]);
    let stderr = text(&run.stderr);
    assert_eq!(run.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("--bounds") && stderr.contains("--shard"),
        "{stderr}"
    );
    assert!(!out.exists());

    // Nor on a shard's folder resumed, whose journal names the shard.
    assert_eq!(run3(&out, &["--shard", "1/2"]).status.code(), Some(0));
    let table = std::fs::read(out.join("table1.csv")).unwrap();
    let run = util::run(&[
        "run",
        "--resume",
        out.to_str().unwrap(),
        "--bounds",
        "in_min=1",
    ]);
    let stderr = text(&run.stderr);
    assert_eq!(run.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("shard 1/2") && stderr.contains("whole batch"),
        "{stderr}"
    );
    assert!(!out.join("junit.xml").exists());
    assert_eq!(std::fs::read(out.join("table1.csv")).unwrap(), table);
}

/// A batch cut short and resumed with `--resume DIR --bounds`: the bounds are of every
/// cycle, those of the journal too, and junit.xml is that of the batch run at once.
#[test]
fn bounds_after_a_resume_are_of_the_whole_batch() {
    let dir = scratch("bounds-resume");
    let spec = "pos_p95_mm=3,tc_max_s=0.1";
    let whole = dir.join("whole");
    assert_eq!(run3(&whole, &["--bounds", spec]).status.code(), Some(1));

    // The journal of a batch killed after its second cycle: its last cycle's line gone.
    let cut = dir.join("cut");
    assert_eq!(run3(&cut, &[]).status.code(), Some(0));
    let journal = cut.join("journal.jsonl");
    let bytes = std::fs::read(&journal).unwrap();
    let last = bytes[..bytes.len() - 1]
        .iter()
        .rposition(|&b| b == b'\n')
        .unwrap();
    std::fs::write(&journal, &bytes[..=last]).unwrap();

    let run = util::run(&[
        "run",
        "--resume",
        cut.to_str().unwrap(),
        "--jobs",
        "2",
        "--bounds",
        spec,
    ]);
    let stdout = text(&run.stdout);
    assert_eq!(run.status.code(), Some(1), "{stdout}{}", text(&run.stderr));
    assert!(
        stdout.contains("resumed: 2 cycles were done already"),
        "{stdout}"
    );
    assert!(stdout.contains("Bounds on the 3 cycles:"), "{stdout}");
    assert_eq!(
        std::fs::read(whole.join("junit.xml")).unwrap(),
        std::fs::read(cut.join("junit.xml")).unwrap()
    );
}

/// A batch run as two shards and merged with `twin merge --bounds`: the bounds are of the
/// whole batch, and junit.xml is that of the batch run at once.
#[test]
fn bounds_on_merged_shards_are_of_the_whole_batch() {
    let dir = scratch("bounds-merge");
    let spec = "pos_p95_mm=3,tc_max_s=0.1";
    let whole = dir.join("whole");
    assert_eq!(run3(&whole, &["--bounds", spec]).status.code(), Some(1));
    let (one, two, merged) = (dir.join("one"), dir.join("two"), dir.join("merged"));
    assert_eq!(run3(&one, &["--shard", "1/2"]).status.code(), Some(0));
    assert_eq!(run3(&two, &["--shard", "2/2"]).status.code(), Some(0));
    let merge = |bounds: &str| {
        util::run(&[
            "merge",
            one.to_str().unwrap(),
            two.to_str().unwrap(),
            "--out",
            merged.to_str().unwrap(),
            "--bounds",
            bounds,
        ])
    };
    let run = merge("pos_p95_mm=3,bogus_max=1");
    assert_eq!(run.status.code(), Some(2), "{}", text(&run.stderr));
    assert!(
        text(&run.stderr).contains("bogus_max"),
        "{}",
        text(&run.stderr)
    );
    assert!(!merged.exists(), "a bad bound stopped nothing");
    let run = merge(spec);
    let stdout = text(&run.stdout);
    assert_eq!(run.status.code(), Some(1), "{stdout}{}", text(&run.stderr));
    assert!(stdout.contains("Bounds on the 3 cycles:"), "{stdout}");
    assert_eq!(
        std::fs::read(whole.join("junit.xml")).unwrap(),
        std::fs::read(merged.join("junit.xml")).unwrap()
    );
}

/// The examples of docs/bounds.md are bounds `twin run` takes: the inline ones of its
/// commands and its TOML file.
#[test]
fn bounds_the_documented_examples_parse() {
    use twin::experiment::bounds::Bounds;
    let doc = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/bounds.md"))
        .unwrap();
    let toml = doc
        .split("```toml\n")
        .nth(1)
        .and_then(|b| b.split("```").next())
        .expect("docs/bounds.md has a TOML example");
    let file = Bounds::from_toml_str(toml, "docs/bounds.md").unwrap();
    assert_eq!(file.checks.len(), 7);
    let inline: Vec<&str> = doc
        .lines()
        .filter_map(|l| l.split("--bounds '").nth(1))
        .filter_map(|l| l.split('\'').next())
        .collect();
    assert!(!inline.is_empty());
    for spec in inline {
        Bounds::from_spec(spec, "--bounds").unwrap_or_else(|e| panic!("{spec}: {e}"));
    }
}
