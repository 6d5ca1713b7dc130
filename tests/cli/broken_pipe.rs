//! Regression: `twin classify DATA.csv --model M | head -1` panicked with "failed printing
//! to stdout: Broken pipe" and a backtrace. Every command exits quietly (code 0, nothing
//! on stderr) when the reader of its stdout goes away, and still finishes its files.

use crate::util::{self, scratch};
use std::io::{BufRead, BufReader, Read};
use std::process::{Child, Stdio};

/// Spawns `twin args` with stdout a pipe, reads one line, closes the pipe and waits:
/// the exit code and stderr.
fn read_one_line_then_close(args: &[String]) -> (Option<i32>, String) {
    let mut child: Child = util::twin()
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("twin runs");
    let mut reader = BufReader::new(child.stdout.take().expect("stdout"));
    let mut line = String::new();
    reader.read_line(&mut line).expect("one line");
    assert!(!line.is_empty(), "{args:?} printed nothing");
    drop(reader);
    let mut stderr = String::new();
    child
        .stderr
        .take()
        .expect("stderr")
        .read_to_string(&mut stderr)
        .expect("stderr");
    let status = child.wait().expect("twin exits");
    (status.code(), stderr)
}

/// Runs `twin args` with stdout a pipe whose reader is already closed.
fn closed_from_the_start(args: &[String]) -> (Option<i32>, String) {
    let (reader, writer) = std::io::pipe().expect("a pipe");
    drop(reader);
    let out = util::twin()
        .args(args)
        .stdout(writer)
        .stderr(Stdio::piped())
        .output()
        .expect("twin runs");
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn strings(args: &[&str]) -> Vec<String> {
    args.iter().map(|s| s.to_string()).collect()
}

#[test]
fn recognize_on_many_frames_into_head_exits_quietly() {
    // 200 frames print far more than a pipe holds, so the command is still writing
    // when the reader goes.
    let frame = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/zone1_nominal.png");
    for json in [false, true] {
        let mut args = strings(&["recognize"]);
        if json {
            args.push("--json".into());
        }
        args.extend(std::iter::repeat_n(frame.to_string(), 200));
        let (code, stderr) = read_one_line_then_close(&args);
        assert_eq!(code, Some(0), "json {json}: {stderr}");
        assert_eq!(stderr, "", "json {json}");
    }
}

#[test]
fn classify_into_head_exits_quietly() {
    // 400 classes make a confusion matrix of about a megabyte: more than a pipe holds.
    let dir = scratch("broken_pipe_classify");
    let p = |n: &str| dir.join(n).to_str().unwrap().to_string();
    let mut csv = String::from("a,b,label\n");
    for i in 0..400 {
        csv += &format!(
            "{:.4},{:.4},class{i}\n",
            i as f64 / 400.0,
            (i % 20) as f64 / 20.0
        );
    }
    std::fs::write(p("data.csv"), csv).unwrap();
    let (code, stderr) =
        closed_from_the_start(&strings(&["train", &p("data.csv"), "--out", &p("m.json")]));
    assert_eq!((code, stderr.as_str()), (Some(0), ""));
    // The model is written although nobody read what train printed.
    assert!(dir.join("m.json").exists());
    let (code, stderr) = read_one_line_then_close(&strings(&[
        "classify",
        &p("data.csv"),
        "--model",
        &p("m.json"),
    ]));
    assert_eq!(code, Some(0), "{stderr}");
    assert_eq!(stderr, "");
}

#[test]
fn every_command_exits_quietly_with_stdout_closed() {
    let dir = scratch("broken_pipe_all");
    let p = |n: &str| dir.join(n).to_str().unwrap().to_string();
    let frame = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/zone1_nominal.png");
    let cases: Vec<(Vec<String>, Option<String>)> = vec![
        (strings(&["--version"]), None),
        (strings(&["recognize", frame]), None),
        (
            strings(&["render", "--zone", "2", "--out", &p("z2.png")]),
            Some(p("z2.json")),
        ),
        (strings(&["insert", "--shape", "circle", "--chamfer"]), None),
        (
            strings(&["dataset", "--patterns", "30", "--out", &p("ds")]),
            Some(p("ds/manifest.json")),
        ),
    ];
    for (args, made) in cases {
        let (code, stderr) = closed_from_the_start(&args);
        assert_eq!(code, Some(0), "{args:?}: {stderr}");
        assert_eq!(stderr, "", "{args:?}");
        if let Some(f) = made {
            assert!(std::path::Path::new(&f).exists(), "{args:?} wrote no {f}");
        }
    }
}
