//! Guards the one zone calibration: every door into the recognizer reads a cell whose
//! LEDs and pegs are not the chapter's the same way. Breaks when one of them builds its
//! own settings again. The cause it was written for: the cycle and `twin serve` built the
//! calibration without the scene's LED diameter and spacing, and the stage's servo used
//! the chapter's LEDs whatever the scene said, so a cell with LEDs 60 mm apart could not
//! find its zone frame in its own cycle.

use crate::util::serve::Served;
use crate::util::{self, ok, scratch};
use std::path::Path;
use twin::cell::protocol::{PartInfo, Reply};
use twin::shape::Class;

/// The default cell with LEDs of 4 mm, 60 mm apart, and pegs of 22 mm.
fn other_cell(dir: &Path) -> std::path::PathBuf {
    let cell =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/cell.toml"))
            .unwrap();
    let mut changed = 0;
    let text: Vec<String> = cell
        .lines()
        .map(|l| {
            let new = match l {
                "diameter_mm = 3.0" => "diameter_mm = 4.0",
                "spacing_mm = 50.0" => "spacing_mm = 60.0",
                "size_mm = 25.0" => "size_mm = 22.0",
                _ => return l.to_string(),
            };
            changed += 1;
            new.to_string()
        })
        .collect();
    assert_eq!(changed, 5, "the LED keys and the three pegs' sizes");
    let path = dir.join("cell-60.toml");
    std::fs::write(&path, text.join("\n") + "\n").unwrap();
    path
}

/// The pieces of `twin recognize --json` as (class, x mm, y mm).
fn recognized(scene: &Path, zone: &str, frame: &Path) -> Vec<(Class, f64, f64)> {
    let json = ok(&[
        "recognize",
        "--scene",
        scene.to_str().unwrap(),
        "--zone",
        zone,
        "--json",
        frame.to_str().unwrap(),
    ]);
    let v: serde_json::Value = serde_json::from_str(json.lines().next().unwrap()).unwrap();
    v["pieces"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| {
            let class = match p["class"].as_str().unwrap() {
                "circle" => Class::Circle,
                "square" => Class::Square,
                _ => Class::RadiusedSquare,
            };
            let c = &p["centroid_mm"];
            (class, c[0].as_f64().unwrap(), c[1].as_f64().unwrap())
        })
        .collect()
}

fn served_parts(reply: &[u8]) -> Vec<PartInfo> {
    match Reply::parse(reply) {
        Ok(Reply::Inf { parts, .. }) => parts,
        other => panic!("{other:?}: {:?}", String::from_utf8_lossy(reply)),
    }
}

#[test]
fn a_cell_with_other_leds_and_pegs_reads_the_same_through_every_door() {
    let dir = scratch("cell_calibration_other_leds");
    let scene = other_cell(&dir);
    let s = scene.to_str().unwrap();
    let frames = dir.join("frames");
    std::fs::create_dir_all(&frames).unwrap();
    for zone in ["1", "2"] {
        let out = frames.join(format!("zone{zone}.png"));
        ok(&[
            "render",
            "--scene",
            s,
            "--zone",
            zone,
            "--seed",
            "4",
            "--out",
            out.to_str().unwrap(),
        ]);
        // The render's truth is not a frame for the service.
        std::fs::remove_file(out.with_extension("json")).unwrap();
    }
    let by_cli = [
        recognized(&scene, "1", &frames.join("zone1.png")),
        recognized(&scene, "2", &frames.join("zone2.png")),
    ];
    assert!(!by_cli[0].is_empty(), "zone 1: no peg recognised");
    assert_eq!(by_cli[1].len(), 6, "zone 2: {:?}", by_cli[1]);

    // The vision service of `twin serve` on the same frames: the same parts, to the
    // wire's two decimals (half its last digit, and the JSON's three decimals' half).
    let served = Served::start(
        "cell_calibration",
        &["--scene", s, "--frames", frames.to_str().unwrap()],
    );
    let mut conn = served.connect();
    for (zone, cli) in [(1u8, &by_cli[0]), (2, &by_cli[1])] {
        let body = format!("SENDINF#{zone}");
        let parts = served_parts(&conn.ask(&util::serve::framed(&body)));
        assert_eq!(parts.len(), cli.len(), "zone {zone}");
        for (p, &(class, x, y)) in parts.iter().zip(cli.iter()) {
            assert_eq!(p.class, class, "zone {zone}");
            assert!(
                (p.x_mm - x).abs() <= 0.0056 && (p.y_mm - y).abs() <= 0.0056,
                "zone {zone}: {p:?} vs {x}, {y}"
            );
        }
    }
    drop(conn);

    // `twin dataset` recognises its own renders of the cell: every part in view found.
    let set = dir.join("set");
    let out = ok(&[
        "dataset",
        "--source",
        "render",
        "--scene",
        s,
        "--patterns",
        "6",
        "--zone",
        "1",
        "--format",
        "csv",
        "--out",
        set.to_str().unwrap(),
    ]);
    assert!(out.contains("0 parts in view were missed"), "{out}");
    let rows = std::fs::read_to_string(set.join("patterns.csv")).unwrap();
    assert_eq!(rows.lines().count(), 7, "a header and six patterns");

    // `twin run`: six cycles inserted, and the blocks, which stand still, where the
    // recognizer put them in the frame above (the light differs, so within the
    // rendered-frame bound of zone 2, 0.3 mm).
    let run = dir.join("run");
    ok(&[
        "run",
        "--cycles",
        "6",
        "--scene",
        s,
        "--seed",
        "1",
        "--jobs",
        "2",
        "--out",
        run.to_str().unwrap(),
    ]);
    let table: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("table1.json")).unwrap()).unwrap();
    let cycles = table["cycles"].as_array().unwrap();
    assert_eq!(cycles.len(), 6);
    for c in cycles {
        assert_eq!(c["inserted"], true, "{c}");
        let r = &c["zone2"]["reported_mm"];
        let (x, y) = (r[0].as_f64().unwrap(), r[1].as_f64().unwrap());
        let near = by_cli[1]
            .iter()
            .any(|&(_, bx, by)| (bx - x).hypot(by - y) <= 0.3);
        assert!(
            near,
            "cycle {}: zone 2 at ({x}, {y}), not at any of {:?}",
            c["cycle"], by_cli[1]
        );
    }
}
