//! Guards `twin insert`: a chamfered square insertion succeeds and prints TA, steps,
//! forces and penetration, `--trace` writes the force trace as CSV, a refused insertion
//! exits 1, and a malformed offset is a usage error.

use crate::util;

use util::{run, scratch};

#[test]
fn insert_prints_the_outcome_and_writes_the_trace() {
    let dir = scratch("insert_cli");
    let trace = dir.join("trace.csv");
    let out = run(&[
        "insert",
        "--shape",
        "square",
        "--chamfer",
        "--offset-mm",
        "1.5,-1",
        "--trace",
        trace.to_str().unwrap(),
    ]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for what in [
        "success",
        "TA:",
        "motion steps",
        "peak force",
        "peak penetration",
    ] {
        assert!(text.contains(what), "{what}: {text}");
    }
    let csv = std::fs::read_to_string(&trace).unwrap();
    assert!(csv.starts_with("t_s,x_mm,y_mm,z_mm,fx_n,fy_n,fz_n"));
    assert!(csv.lines().count() > 100);

    let out = run(&[
        "insert",
        "--shape",
        "radiused-square",
        "--no-chamfer",
        "--angle-deg",
        "90",
    ]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stdout).contains("FAILED"));

    let out = run(&[
        "insert",
        "--shape",
        "circle",
        "--chamfer",
        "--offset-mm",
        "1",
    ]);
    assert_eq!(out.status.code(), Some(2));
    let out = run(&["insert", "--shape", "circle", "--offset-mm", "1,1"]);
    assert_eq!(
        out.status.code(),
        Some(2),
        "one of --chamfer / --no-chamfer is required"
    );
}
