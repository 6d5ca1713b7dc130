//! `twin run` as a user runs it: the real binary, the chapter's 18 cycles, its files.
//!
//! Two 18-cycle runs in all (each about 10 s in the dev profile): `--jobs 1` with stdout
//! read, and `--jobs 2` with stdout already closed (the reader gone, as after `| head`).
//! Everything else is asserted on their outputs. The bad-input cases stop before any cycle.

use crate::util::{self, scratch};
use std::path::{Path, PathBuf};
use std::process::{Output, Stdio};

/// The columns `table1.csv` opens with, as its contract (docs/table1.md) writes them (typed here, not
/// taken from `twin::experiment::table`).
const CONTRACT: [&str; 17] = [
    "cycle",
    "IN",
    "P",
    "Ch",
    "TC_s",
    "TA_s",
    "zone1_x_mm",
    "zone1_y_mm",
    "zone1_rz_deg",
    "zone1_err_x_mm",
    "zone1_err_y_mm",
    "zone1_err_rz_deg",
    "zone2_x_mm",
    "zone2_y_mm",
    "zone2_err_x_mm",
    "zone2_err_y_mm",
    "NC",
];

fn run_args(jobs: &str, out: &Path) -> Vec<String> {
    let out = out.to_str().expect("a UTF-8 scratch path");
    ["run", "--cycles", "18", "--jobs", jobs, "--out", out]
        .iter()
        .map(|s| s.to_string())
        .collect()
}

/// `twin args` with stdout a pipe whose reader has already gone: what `twin run | head -1`
/// meets, since `twin run` prints its table once, after the batch (stderr is captured).
fn with_stdout_closed(args: &[String]) -> Output {
    let (reader, writer) = std::io::pipe().expect("a pipe");
    drop(reader);
    util::twin()
        .args(args)
        .stdout(writer)
        .stderr(Stdio::piped())
        .output()
        .expect("twin runs")
}

/// `%XX` escapes decoded (the report writes paths URL-encoded).
fn url_decode(s: &str) -> String {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%'
            && let Some(v) = s
                .get(i + 1..i + 3)
                .and_then(|h| u8::from_str_radix(h, 16).ok())
        {
            out.push(v);
            i += 3;
            continue;
        }
        out.push(b[i]);
        i += 1;
    }
    String::from_utf8(out).expect("UTF-8 path")
}

/// The values of every `src` and `href` attribute (`xlink:href` included) of a page.
fn references(html: &str) -> Vec<String> {
    let mut out = Vec::new();
    for attr in [" src=\"", " href=\"", ":href=\""] {
        let mut rest = html;
        while let Some(i) = rest.find(attr) {
            rest = &rest[i + attr.len()..];
            let end = rest.find('"').expect("a closed attribute");
            out.push(rest[..end].to_string());
            rest = &rest[end..];
        }
    }
    out
}

fn read(path: PathBuf) -> Vec<u8> {
    std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn run_18_cycles_gives_the_same_files_whatever_jobs_and_a_complete_report() {
    let dir = scratch("run_cli_18");
    let (a, b) = (dir.join("A"), dir.join("B"));

    let one = util::twin()
        .args(run_args("1", &a))
        .output()
        .expect("twin runs");
    let stdout = String::from_utf8_lossy(&one.stdout);
    let stderr = String::from_utf8_lossy(&one.stderr);
    assert_eq!(one.status.code(), Some(0), "{stderr}");
    // The progress bar stays off when stderr is not a terminal.
    assert_eq!(stderr, "", "jobs 1 wrote to stderr");
    let report = a.join("report.html");
    assert!(
        stdout.lines().any(|l| l.contains(report.to_str().unwrap())),
        "stdout does not name {}:\n{stdout}",
        report.display()
    );

    // The reader of stdout is gone: exit 0, nothing on stderr, and every file written.
    let two = with_stdout_closed(&run_args("2", &b));
    let stderr = String::from_utf8_lossy(&two.stderr);
    assert_eq!(two.status.code(), Some(0), "{stderr}");
    assert_eq!(stderr, "", "jobs 2 with stdout closed wrote to stderr");

    for name in ["table1.csv", "table1.json"] {
        let (x, y) = (read(a.join(name)), read(b.join(name)));
        assert!(x == y, "{name} differs between --jobs 1 and --jobs 2");
    }
    let json: serde_json::Value =
        serde_json::from_slice(&read(a.join("table1.json"))).expect("table1.json parses");
    assert!(json.is_object(), "table1.json is an object");

    // The contract columns, read by python3's csv module (a reader we did not write).
    let rows = util::python_csv_rows(&a.join("table1.csv"));
    assert_eq!(rows.len(), 19, "a header and 18 cycles");
    assert_eq!(rows[0][..17], CONTRACT, "the contract's first 17 columns");
    for (k, row) in rows[1..].iter().enumerate() {
        assert_eq!(row.len(), rows[0].len(), "row {}", k + 1);
        assert_eq!(row[0], (k + 1).to_string(), "cycles in order");
    }

    // Every file the page references is beside it, and so is every zone frame of every
    // cycle, as the overlay (colour, the contour drawn on).
    let html = String::from_utf8(read(report)).expect("UTF-8 report");
    let refs = references(&html);
    for r in &refs {
        assert!(
            !r.contains("://") && !r.starts_with('/') && !r.starts_with("data:"),
            "not a relative path: {r}"
        );
        let file = a.join(url_decode(r));
        assert!(file.is_file(), "report.html references {r}, not there");
    }
    for cycle in 1..=18 {
        for zone in [1u8, 2] {
            let name = format!("frames/cycle{cycle:02}_zone{zone}.png");
            assert!(
                refs.iter().any(|r| url_decode(r) == name),
                "report.html does not show {name}"
            );
            let img = image::open(a.join(&name))
                .unwrap_or_else(|e| panic!("{name}: {e}"))
                .into_rgb8();
            assert_eq!(img.dimensions(), (640, 480), "{name}");
            assert!(
                img.pixels()
                    .any(|p| *p == twin::experiment::report::CONTOUR),
                "{name} has no contour drawn"
            );
        }
    }
    for stem in ["figure20", "figure21", "figure22"] {
        assert!(html.contains(&format!("<figure id=\"{stem}\">")), "{stem}");
        for ext in ["png", "svg"] {
            assert!(a.join(format!("{stem}.{ext}")).is_file(), "{stem}.{ext}");
        }
    }
}

/// `twin run` with `extra` arguments: exit code 2 and one message naming `named`, and no
/// batch run (no table written).
fn refused(dir: &Path, extra: &[&str], named: &Path) {
    let out_dir = dir.join("out");
    let mut args = vec!["run", "--cycles", "1", "--out", out_dir.to_str().unwrap()];
    args.extend_from_slice(extra);
    let out = util::run(&args);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
    assert!(
        stderr.contains(named.to_str().unwrap()),
        "{args:?}: the message does not name {}: {stderr}",
        named.display()
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(!out_dir.join("table1.csv").exists(), "{args:?} ran a batch");
}

#[test]
fn run_refuses_a_bad_scene_naming_the_file() {
    let dir = scratch("run_cli_bad_scene");
    let broken = dir.join("broken.toml");
    std::fs::write(&broken, "[table\nsize_mm = ").unwrap();
    refused(&dir, &["--scene", broken.to_str().unwrap()], &broken);
    // A scene that parses but whose peg is absurdly dense: refused before any cycle runs.
    let dense = dir.join("dense.toml");
    let text = twin::scene::DEFAULT_SCENE_TOML;
    assert!(
        text.contains("density_kg_mm3 = 2.7e-6"),
        "the default peg density"
    );
    std::fs::write(
        &dense,
        text.replace("density_kg_mm3 = 2.7e-6", "density_kg_mm3 = 1e308"),
    )
    .unwrap();
    refused(&dir, &["--scene", dense.to_str().unwrap()], &dense);
    let missing = dir.join("no such scene.toml");
    refused(&dir, &["--scene", missing.to_str().unwrap()], &missing);
}

#[test]
fn run_refuses_a_bad_model_naming_the_file() {
    let dir = scratch("run_cli_bad_model");
    let p = |n: &str| dir.join(n);
    let garbage = p("garbage.json");
    std::fs::write(&garbage, "{\"format\": \"fuzzy-artmap\", ").unwrap();
    refused(&dir, &["--model", garbage.to_str().unwrap()], &garbage);
    let missing = p("missing.json");
    refused(&dir, &["--model", missing.to_str().unwrap()], &missing);
    // A real model, made by `twin train`, of the wrong network: two features, not pegs.
    let data = p("two.csv");
    std::fs::write(&data, "a,b,label\n0.1,0.2,x\n0.9,0.8,y\n").unwrap();
    let wrong = p("wrong.json");
    let trained = util::run(&[
        "train",
        data.to_str().unwrap(),
        "--out",
        wrong.to_str().unwrap(),
    ]);
    assert!(
        trained.status.success(),
        "{}",
        String::from_utf8_lossy(&trained.stderr)
    );
    refused(&dir, &["--model", wrong.to_str().unwrap()], &wrong);
}
