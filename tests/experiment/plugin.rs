//! `twin run --recognizer`: the user's eye in the cell. The built-in eye through the
//! plug-in door, a plain OpenCV eye the project did not write (examples/), and plug-ins
//! that misbehave in every way the contract names, each a small script written here.

use crate::util::{self, scratch};
use std::path::{Path, PathBuf};

fn venv_python() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("target/venv/bin/python")
}

/// `twin run` with `args` into `out`; returns (exit code, stderr).
fn run_into(out: &Path, args: &[&str]) -> (Option<i32>, String) {
    let mut all = vec!["run", "--out", out.to_str().expect("a UTF-8 path")];
    all.extend_from_slice(args);
    let o = util::run(&all);
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// The rows of `table1.csv` as read by Python's csv module, keyed by column name.
fn table(out: &Path) -> Vec<std::collections::BTreeMap<String, String>> {
    let rows = util::python_csv_rows(&out.join("table1.csv"));
    let (head, rows) = rows.split_first().expect("a header");
    rows.iter()
        .map(|r| head.iter().cloned().zip(r.iter().cloned()).collect())
        .collect()
}

/// No file of `out` is a temporary one left behind, and the frames handed to the
/// plug-in are all gone.
fn assert_nothing_half_written(out: &Path) {
    for entry in walk(out) {
        let name = entry.file_name().unwrap().to_string_lossy().into_owned();
        assert!(
            !name.ends_with(".tmp"),
            "{} is left behind",
            entry.display()
        );
    }
    assert!(
        !out.join("recognizer-frames").exists(),
        "the plug-in's frames folder is left behind"
    );
}

fn walk(dir: &Path) -> Vec<PathBuf> {
    let mut files = Vec::new();
    for e in std::fs::read_dir(dir).expect("the folder lists") {
        let p = e.expect("an entry").path();
        if p.is_dir() {
            files.extend(walk(&p));
        } else {
            files.push(p);
        }
    }
    files
}

#[test]
fn the_built_in_eye_through_the_plugin_door_gives_the_same_table() {
    let dir = scratch("plugin_door");
    let (built_in, door) = (dir.join("built-in"), dir.join("door"));
    let (code, err) = run_into(&built_in, &["--cycles", "18", "--jobs", "2"]);
    assert_eq!(code, Some(0), "{err}");
    let plugin = format!("{} recognize --plugin", env!("CARGO_BIN_EXE_twin"));
    let (code, err) = run_into(
        &door,
        &["--cycles", "18", "--jobs", "2", "--recognizer", &plugin],
    );
    assert_eq!(code, Some(0), "{err}");
    let a = std::fs::read(built_in.join("table1.csv")).unwrap();
    let b = std::fs::read(door.join("table1.csv")).unwrap();
    assert!(a == b, "table1.csv differs through the plug-in door");
    assert_nothing_half_written(&door);
}

#[test]
fn the_opencv_eye_runs_the_cycle_and_compares_worse_in_zone_1() {
    let dir = scratch("plugin_opencv");
    let (built_in, opencv) = (dir.join("built-in"), dir.join("opencv"));
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/opencv_recognizer.py");
    let plugin = format!("{} {}", venv_python().display(), script.display());
    let (code, err) = run_into(
        &opencv,
        &["--cycles", "18", "--jobs", "2", "--recognizer", &plugin],
    );
    assert_eq!(code, Some(0), "{err}");
    let rows = table(&opencv);
    assert_eq!(rows.len(), 18);
    let named = rows.iter().filter(|r| r["NC"] == "Y").count();
    assert!(named >= 15, "the OpenCV eye named {named} of 18 pegs");
    for r in rows.iter().filter(|r| r["NC"] == "Y") {
        let e: f64 = r["zone1_err_x_mm"]
            .parse::<f64>()
            .unwrap()
            .hypot(r["zone1_err_y_mm"].parse().unwrap());
        assert!(
            e < 3.0,
            "cycle {}: zone-1 position error {e} mm",
            r["cycle"]
        );
    }
    assert_nothing_half_written(&opencv);

    // The same cycles seen by the built-in eye: the plain OpenCV eye is worse where it
    // finds the pegs' centroids (its mask's moments, no sub-pixel edge), and the paired
    // test says so.
    let (code, err) = run_into(&built_in, &["--cycles", "18", "--jobs", "2"]);
    assert_eq!(code, Some(0), "{err}");
    let report = dir.join("compare");
    let o = util::run(&[
        "compare",
        built_in.to_str().unwrap(),
        opencv.to_str().unwrap(),
        "--out",
        report.to_str().unwrap(),
        "--fail-if-worse",
    ]);
    assert_eq!(
        o.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(report.join("compare.json")).unwrap()).unwrap();
    let verdict = |column: &str| {
        json["columns"]
            .as_array()
            .unwrap()
            .iter()
            .find(|c| c["column"] == column)
            .map(|c| c["verdict"].as_str().unwrap().to_string())
            .unwrap()
    };
    for column in ["zone1_err_x_mm", "zone1_err_y_mm", "zone1_err_pos_mm"] {
        assert_eq!(verdict(column), "worse", "{column}");
    }
}

/// A plug-in that passes every frame to `twin recognize --plugin` but misbehaves, as
/// `mode` says, on its third (cycle 2's zone-1 frame, with one job).
const MISBEHAVING: &str = r#"
import json, subprocess, sys, time
twin, mode = sys.argv[1], sys.argv[2]
inner = subprocess.Popen([twin, "recognize", "--plugin"], stdin=subprocess.PIPE,
                         stdout=subprocess.PIPE, text=True)
n = 0
for line in sys.stdin:
    n += 1
    print(f"frame {n}", file=sys.stderr, flush=True)
    if n == 3:
        if mode == "crash":
            sys.exit(3)
        if mode == "hang":
            # A worker of its own, which must die with it.
            worker = subprocess.Popen(["sleep", "3600"])
            with open(sys.argv[3], "w") as f:
                f.write(str(worker.pid))
            time.sleep(3600)
        if mode == "garbage":
            print("<html>not json</html>", flush=True)
            continue
        if mode == "schema":
            print(json.dumps({"frame": json.loads(line)["frame"], "image": 5}), flush=True)
            continue
    inner.stdin.write(line)
    inner.stdin.flush()
    reply = inner.stdout.readline()
    if n == 3 and mode == "wrong_frame":
        reply = reply.replace(json.loads(line)["frame"], "/elsewhere/frame.png")
    sys.stdout.write(reply)
    sys.stdout.flush()
"#;

/// Runs 3 cycles with one job under the misbehaving plug-in; returns the table and out.
fn misbehave(mode: &str) -> (Vec<std::collections::BTreeMap<String, String>>, PathBuf) {
    let dir = scratch(&format!("plugin_{mode}"));
    let script = dir.join("eye.py");
    std::fs::write(&script, MISBEHAVING).unwrap();
    let out = dir.join("out");
    let plugin = format!(
        "{} {} {} {mode} {}",
        venv_python().display(),
        script.display(),
        env!("CARGO_BIN_EXE_twin"),
        dir.join("worker.pid").display()
    );
    let (code, err) = run_into(
        &out,
        &[
            "--cycles",
            "3",
            "--jobs",
            "1",
            "--recognizer",
            &plugin,
            "--recognizer-timeout",
            "2",
        ],
    );
    assert_eq!(code, Some(0), "{mode}: {err}");
    let rows = table(&out);
    assert_eq!(rows.len(), 3, "{mode}: the batch finished");
    assert_nothing_half_written(&out);
    (rows, out)
}

/// The plug-in's fault fails cycle 2 with `reason`; the restarted plug-in serves cycle 3.
fn assert_only_cycle_2_failed(mode: &str, reason: &str) {
    let (rows, _) = misbehave(mode);
    assert_eq!(rows[0]["failure"], "", "{mode}: cycle 1");
    assert!(
        rows[1]["failure"].contains("recognizer plug-in") && rows[1]["failure"].contains(reason),
        "{mode}: cycle 2's failure is {:?}, not about {reason:?}",
        rows[1]["failure"]
    );
    assert_eq!(
        rows[2]["failure"], "",
        "{mode}: cycle 3 (the plug-in restarted)"
    );
    assert_eq!(rows[2]["IN"], "Y", "{mode}: cycle 3 inserted");
}

#[test]
fn a_plugin_that_crashes_on_its_third_frame_fails_that_cycle_only() {
    assert_only_cycle_2_failed("crash", "exited before it answered (exit status: 3)");
}

#[test]
fn a_plugin_that_hangs_is_timed_out_and_killed_with_what_it_started() {
    assert_only_cycle_2_failed("hang", "no reply in 2.0 s");
    let pid = std::fs::read_to_string(scratch_path("plugin_hang").join("worker.pid")).unwrap();
    // Gone, or a zombie waiting for a reaper (a container's init may not reap).
    let state = std::fs::read_to_string(format!("/proc/{}/stat", pid.trim()))
        .map(|s| s.rsplit(')').next().unwrap_or("").trim().chars().next())
        .ok()
        .flatten();
    assert!(
        matches!(state, None | Some('Z')),
        "the plug-in's worker {pid} lives on ({state:?})"
    );
}

/// The folder `scratch(name)` made, without emptying it.
fn scratch_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_TARGET_TMPDIR")).join(name)
}

#[test]
fn a_plugin_that_prints_garbage_fails_that_cycle_only() {
    assert_only_cycle_2_failed("garbage", "not JSON");
}

#[test]
fn a_plugin_that_breaks_the_schema_fails_that_cycle_only() {
    assert_only_cycle_2_failed("schema", "breaks the schema");
}

#[test]
fn a_plugin_that_answers_another_frame_fails_that_cycle_only() {
    assert_only_cycle_2_failed("wrong_frame", "answers another frame (frame.png)");
}

#[test]
fn a_plugins_stderr_goes_to_its_log() {
    let (rows, out) = misbehave("stderr");
    assert!(rows.iter().all(|r| r["failure"].is_empty()), "{rows:?}");
    let log = std::fs::read_to_string(out.join("recognizer.log")).expect("recognizer.log");
    // Six frames: two per cycle.
    assert!(log.contains("frame 6"), "{log}");
}

#[test]
fn a_plugin_that_cannot_start_is_an_error_before_the_first_cycle() {
    let dir = scratch("plugin_never_starts");
    for (i, (plugin, cause)) in [
        ("/nonexistent/eye --fast", "cannot start /nonexistent/eye"),
        ("sh -c 'exit 4'", "exited as it started (exit status: 4)"),
        ("eye 'unclosed", "cannot split it into words"),
    ]
    .into_iter()
    .enumerate()
    {
        let out = dir.join(format!("out{i}"));
        let (code, err) = run_into(&out, &["--cycles", "3", "--recognizer", plugin]);
        assert_eq!(code, Some(2), "{plugin}: {err}");
        assert!(
            err.contains(cause) && err.contains("--recognizer"),
            "{plugin}: {err}"
        );
        assert!(!out.join("table1.csv").exists(), "{plugin}: a batch ran");
        assert!(
            !out.join("journal.jsonl").exists(),
            "{plugin}: a journal was begun"
        );
    }
}
