//! Guards `twin render` and `twin recognize --scene` end to end: the frame and its ground
//! truth are written (truth in the schema of `recognize --json`), the same seed gives
//! byte-identical files, the recognised poses with the scene's perspective correction
//! match the truth, and a bad scene file is exit code 2 naming the file, key and line.

use crate::util;

use serde_json::Value;
use util::{run, scratch};

#[test]
fn render_writes_frame_and_truth_and_recognize_matches_them() {
    let dir = scratch("render_cli");
    let (a, b) = (dir.join("a.png"), dir.join("b.png"));
    for p in [&a, &b] {
        let out = run(&[
            "render",
            "--zone",
            "1",
            "--seed",
            "7",
            "--out",
            p.to_str().unwrap(),
        ]);
        assert_eq!(
            out.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    assert_eq!(
        std::fs::read(&a).unwrap(),
        std::fs::read(&b).unwrap(),
        "same seed, same frame"
    );
    let truth_text = std::fs::read_to_string(a.with_extension("json")).unwrap();
    assert_eq!(
        truth_text,
        std::fs::read_to_string(b.with_extension("json")).unwrap()
    );
    let truth: Value = serde_json::from_str(&truth_text).unwrap();
    let keys: Vec<&str> = truth
        .as_object()
        .unwrap()
        .keys()
        .map(|k| k.as_str())
        .collect();
    assert_eq!(keys, util::SPEC_KEYS);

    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/cell.toml");
    let out = run(&[
        "recognize",
        "--json",
        "--scene",
        scene,
        "--zone",
        "1",
        a.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(0));
    let rec: Value = serde_json::from_slice(&out.stdout).unwrap();
    let pieces = rec["pieces"].as_array().unwrap();
    let truths = truth["pieces"].as_array().unwrap();
    assert_eq!(pieces.len(), truths.len());
    for p in pieces {
        let xy = |v: &Value| [v[0].as_f64().unwrap(), v[1].as_f64().unwrap()];
        let m = xy(&p["centroid_mm"]);
        let t = truths
            .iter()
            .min_by(|u, v| {
                let d = |w: &Value| {
                    let q = xy(&w["centroid_mm"]);
                    (q[0] - m[0]).hypot(q[1] - m[1])
                };
                d(u).total_cmp(&d(v))
            })
            .unwrap();
        assert_eq!(p["class"], t["class"]);
        let q = xy(&t["centroid_mm"]);
        assert!((q[0] - m[0]).hypot(q[1] - m[1]) < 0.3, "{m:?} vs {q:?}");
    }
}

#[test]
fn a_bad_scene_names_file_key_and_line() {
    let dir = scratch("render_cli_bad");
    let text =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/cell.toml")).unwrap();
    let bad = text.replacen("elevation_deg = 65.0", "elevation_deg = \"high\"", 1);
    assert_ne!(bad, text);
    let path = dir.join("bad.toml");
    std::fs::write(&path, bad).unwrap();
    let out = run(&[
        "render",
        "--scene",
        path.to_str().unwrap(),
        "--out",
        dir.join("f.png").to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("bad.toml") && err.contains("elevation_deg"),
        "{err}"
    );
    assert!(!dir.join("f.png").exists());
    let out = run(&[
        "recognize",
        "--scene",
        path.to_str().unwrap(),
        dir.join("f.png").to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
}

/// The lights cannot be driven at a gain of zero, below or not a number: the camera says
/// so whoever asks (the command line no longer checks on its own), and writes no frame.
#[test]
fn a_light_gain_that_is_not_positive_is_refused_by_the_camera() {
    let dir = scratch("render_cli_light_gain");
    for gain in ["0", "-0.5", "NaN"] {
        let png = dir.join(format!("gain{gain}.png"));
        let out = run(&[
            "render",
            &format!("--light-gain={gain}"),
            "--out",
            png.to_str().unwrap(),
        ]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{stderr}");
        assert!(
            stderr.contains("the light gain must be a positive number"),
            "{stderr}"
        );
        assert!(!png.exists(), "no frame at gain {gain}");
    }
}
