//! The harness that every integration test shares: drawn frames with known truth, the
//! `twin` binary, and scratch files.
#![allow(dead_code)]

pub mod camera;
pub mod camera_figures;
pub mod serve;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use twin::shape::{Class, Shape};
use twin::synthetic::{FrameSpec, PartSpec};

/// The conditions of one frame of the vision matrix: light gain, scale, LED line angle.
#[derive(Clone, Copy, Debug)]
pub struct Conditions {
    pub gain: f64,
    pub scale_px_per_mm: f64,
    pub led_line_deg: f64,
    pub seed: u64,
}

/// A frame with three parts (one per class) at `size_mm`, rotated by `rotation_deg`
/// plus a per-class offset, under `c`: gradient, noise sigma 4 and shadows included.
pub fn three_part_frame(size_mm: f64, rotation_deg: f64, c: Conditions) -> FrameSpec {
    let jitter =
        |k: u64| ((c.seed.wrapping_mul(2654435761).wrapping_add(k * 97)) % 1000) as f64 / 1000.0;
    let positions = [[35.0, 40.0], [92.0, 42.0], [62.0, 86.0]];
    let parts = Class::ALL
        .iter()
        .zip(positions)
        .enumerate()
        .map(|(k, (&class, p))| PartSpec {
            shape: Shape::new(class, size_mm),
            centroid_mm: [
                p[0] + 4.0 * jitter(k as u64) - 2.0,
                p[1] + 4.0 * jitter(k as u64 + 7) - 2.0,
            ],
            orientation_deg: rotation_deg + 37.0 * k as f64,
        })
        .collect();
    FrameSpec {
        scale_px_per_mm: c.scale_px_per_mm,
        led_line_deg: c.led_line_deg,
        light_gain: c.gain,
        gradient: [0.3, -0.2],
        noise_sigma: 4.0,
        parts,
        seed: c.seed,
        ..FrameSpec::default()
    }
}

/// The top-level keys of the spec's JSON object, in order (`rejected` included).
pub const SPEC_KEYS: [&str; 6] = [
    "image",
    "leds_px",
    "scale_px_per_mm",
    "pieces",
    "rejected",
    "timing_us",
];

/// The `twin` binary built for these tests.
pub fn twin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_twin"))
}

/// Runs `twin` with `args` and returns its output.
pub fn run(args: &[&str]) -> Output {
    twin().args(args).output().expect("the twin binary runs")
}

/// Runs the `twin` binary, asserts exit code 0 (showing stderr otherwise), returns stdout.
pub fn ok(args: &[&str]) -> String {
    let out = run(args);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// The Python of the tests' reference consumers: the virtual environment that
/// `make deps` (scripts/install-python-tools.sh) makes in target/venv, never the system's.
pub fn python() -> Command {
    let venv = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/venv/bin/python");
    assert!(
        venv.exists(),
        "{} is missing: run `make deps` (scripts/install-python-tools.sh)",
        venv.display()
    );
    Command::new(venv)
}

/// Runs a Python script (`python -c script args...`, in [`python`]'s environment), a
/// consumer the project did not write, asserts that it succeeds (showing its stderr
/// otherwise) and parses the JSON it prints.
pub fn python_json<T: serde::de::DeserializeOwned>(script: &str, args: &[&std::ffi::OsStr]) -> T {
    let out = python()
        .args(["-c", script])
        .args(args)
        .output()
        .expect("python runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("python printed JSON")
}

/// The rows of a CSV file as Python's csv module reads them.
pub fn python_csv_rows(path: &Path) -> Vec<Vec<String>> {
    let script = r#"
import csv, json, sys
with open(sys.argv[1], newline="") as f:
    print(json.dumps(list(csv.reader(f))))
"#;
    python_json(script, &[path.as_os_str()])
}

/// Of the rendered parts `in_view`, the one whose centroid is nearest `px` (a piece's
/// centroid), image px.
pub fn nearest_part<'a>(
    in_view: &[&'a twin::render::PartTruth],
    px: [f64; 2],
) -> &'a twin::render::PartTruth {
    let d = |q: [f64; 2]| (q[0] - px[0]).hypot(q[1] - px[1]);
    in_view
        .iter()
        .min_by(|a, b| d(a.centroid_px).total_cmp(&d(b.centroid_px)))
        .expect("a part in view")
}

/// A fresh scratch directory for one test.
pub fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

/// Pairs each recognised piece with the drawn part nearest its centroid (within 5 px);
/// scan order alone can swap parts whose top rows are within a pixel.
pub fn match_truth<'a>(
    pieces: &'a [twin::vision::Piece],
    truth: &'a twin::synthetic::FrameTruth,
) -> Vec<(&'a twin::vision::Piece, &'a twin::synthetic::TruthPart)> {
    let d = |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).hypot(a[1] - b[1]);
    pieces
        .iter()
        .map(|p| {
            let t = truth
                .parts
                .iter()
                .min_by(|a, b| {
                    d(a.centroid_px, p.centroid_px).total_cmp(&d(b.centroid_px, p.centroid_px))
                })
                .expect("a drawn part");
            assert!(
                d(t.centroid_px, p.centroid_px) < 5.0,
                "piece at {:?} matches no drawn part",
                p.centroid_px
            );
            (p, t)
        })
        .collect()
}

/// Mean grey level of the (2r+1)^2 window around pixel (x, y), clipped to the image.
pub fn window_mean(img: &image::GrayImage, x: f64, y: f64, r: i64) -> f64 {
    let (w, h) = (img.width() as i64, img.height() as i64);
    let (cx, cy) = (x.floor() as i64, y.floor() as i64);
    let (mut sum, mut n) = (0.0f64, 0.0f64);
    for j in (cy - r).max(0)..=(cy + r).min(h - 1) {
        for i in (cx - r).max(0)..=(cx + r).min(w - 1) {
            sum += img.get_pixel(i as u32, j as u32)[0] as f64;
            n += 1.0;
        }
    }
    sum / n.max(1.0)
}

/// Centroid (pixel centres at i + 0.5) and count of the pixels above `threshold` within
/// `radius` px of (x, y).
pub fn blob_centroid(
    img: &image::GrayImage,
    x: f64,
    y: f64,
    radius: f64,
    threshold: u8,
) -> ([f64; 2], usize) {
    let (mut sx, mut sy, mut n) = (0.0, 0.0, 0usize);
    let r = radius.ceil() as i64;
    for j in (y as i64 - r).max(0)..=(y as i64 + r).min(img.height() as i64 - 1) {
        for i in (x as i64 - r).max(0)..=(x as i64 + r).min(img.width() as i64 - 1) {
            let (px, py) = (i as f64 + 0.5, j as f64 + 0.5);
            if (px - x).hypot(py - y) <= radius && img.get_pixel(i as u32, j as u32)[0] > threshold
            {
                sx += px;
                sy += py;
                n += 1;
            }
        }
    }
    ([sx / n.max(1) as f64, sy / n.max(1) as f64], n)
}

/// The pose of one fixture cycle in one zone: reported, exact, and their difference.
fn fixture_pose(
    truth_mm: [f64; 2],
    truth_deg: Option<f64>,
    error_mm: [f64; 2],
    error_deg: Option<f64>,
) -> twin::experiment::ZonePose {
    // The reply carries 2 decimals; the error is what those 2 decimals leave.
    let round2 = |v: f64| (v * 100.0).round() / 100.0;
    let reported_mm = [
        round2(truth_mm[0] + error_mm[0]),
        round2(truth_mm[1] + error_mm[1]),
    ];
    let reported_deg = truth_deg.zip(error_deg).map(|(t, e)| round2(t + e));
    twin::experiment::ZonePose {
        reported_mm,
        reported_deg,
        truth_mm,
        truth_deg,
        error_mm: [reported_mm[0] - truth_mm[0], reported_mm[1] - truth_mm[1]],
        error_deg: reported_deg.zip(truth_deg).map(|(r, t)| r - t),
    }
}

/// The zone-1 place of the fixture's cycle `k` (from 0): the chapter's four locations,
/// moved into the drawn frame's view.
pub fn fixture_location_mm(k: usize) -> [f64; 2] {
    [[45.0, 40.0], [135.0, 40.0], [135.0, 100.0], [45.0, 100.0]][k % 4]
}

/// The zone-2 hole of the fixture (fixed, as the chapter's female blocks are).
pub const FIXTURE_HOLE_MM: [f64; 2] = [84.0, 70.0];

/// Eighteen records in the chapter's protocol (S, S, S, R, R, R, C, C, C, chamfered then
/// chamferless, the turn 10 degrees more each cycle) with small made-up errors, written
/// by hand and not by the cycle: cycle 5 fails with a reason holding a comma, a quote
/// and a line break; cycle 14 gives no zone-2 pose.
pub fn fixture_records() -> Vec<twin::experiment::CycleRecord> {
    use twin::experiment::{CycleRecord, StageVisit};
    let pieces = [Class::Square, Class::RadiusedSquare, Class::Circle];
    (0..18)
        .map(|k| {
            let piece = pieces[(k % 9) / 3];
            let placed_deg = 10.0 * (k + 1) as f64;
            let turn = piece.reduce_orientation_deg(placed_deg);
            let wobble = |s: f64| ((k as f64 * 1.7 + s).sin() * 0.4 * 1000.0).round() / 1000.0;
            let zone1 = fixture_pose(
                fixture_location_mm(k),
                turn,
                [wobble(0.3), wobble(1.1)],
                turn.map(|_| 3.0 * wobble(2.0)),
            );
            let zone2 = fixture_pose(
                FIXTURE_HOLE_MM,
                piece.reduce_orientation_deg(0.0),
                [wobble(0.7) / 2.0, wobble(2.9) / 2.0],
                piece.reduce_orientation_deg(0.0).map(|_| wobble(0.1)),
            );
            let failed = k == 4;
            let stage = |zone: f64| StageVisit {
                slip_mm: 1.5 + 0.25 * zone + 0.01 * k as f64,
                iterations: 2 + k % 2,
                residual_px: 0.125 + 0.01 * k as f64,
                time_s: 1.5 * zone,
            };
            CycleRecord {
                cycle: k + 1,
                piece,
                chamfer: k < 9,
                location: k % 4 + 1,
                placed_deg,
                light_gain: 0.75 + 0.025 * k as f64,
                key_intensity: 0.8 + 0.01 * k as f64,
                inserted: !failed,
                failure: failed.then(|| {
                    twin::experiment::Failure::new(
                        twin::experiment::CycleStage::Insertion,
                        "jammed at 12.5 mm, \"stuck\"\nafter 3 tries",
                    )
                }),
                tc_s: (!failed).then_some(70.0 + 0.5 * k as f64),
                ta_s: (!failed).then_some(28.0 + 0.25 * k as f64),
                zone1: Some(zone1),
                zone2: (k != 13).then_some(zone2),
                network_class: Some(piece),
                nc: true,
                grasp_offset_mm: Some([0.1, -0.05 * k as f64]),
                grasp_angle_deg: turn.map(|_| 0.5),
                insert_offset_mm: (!failed).then_some([0.2, -0.1]),
                insert_angle_deg: (!failed).then_some(0.3),
                peak_force_n: Some([4.0, 3.5, 20.0 + k as f64]),
                searched: Some(k >= 9),
                insert_steps: (!failed).then_some(140 + k),
                stage1: Some(stage(1.0)),
                stage2: (k != 13).then(|| stage(2.0)),
                resends: k % 3,
                size_mm: None,
                vision_offset_mm: [0.0, 0.0],
                vision_angle_deg: 0.0,
            }
        })
        .collect()
}

/// A drawn zone-1 frame of a fixture cycle: its peg at the record's exact pose.
pub fn fixture_zone1_frame(
    record: &twin::experiment::CycleRecord,
) -> (image::GrayImage, twin::synthetic::FrameTruth) {
    let z = record.zone1.as_ref().expect("a zone-1 pose");
    twin::synthetic::draw(&FrameSpec {
        parts: vec![PartSpec {
            shape: Shape::new(record.piece, 25.0),
            centroid_mm: z.truth_mm,
            orientation_deg: z.truth_deg.unwrap_or(0.0),
        }],
        noise_sigma: 3.0,
        seed: record.cycle as u64,
        ..FrameSpec::default()
    })
}

/// A drawn zone-2 frame of a fixture cycle: the female block of its piece at the fixed hole.
pub fn fixture_zone2_frame(
    record: &twin::experiment::CycleRecord,
) -> (image::GrayImage, twin::synthetic::FrameTruth) {
    twin::synthetic::draw(&FrameSpec {
        blocks: vec![twin::synthetic::BlockSpec {
            hole: PartSpec {
                shape: Shape::new(record.piece, 25.1),
                centroid_mm: FIXTURE_HOLE_MM,
                orientation_deg: 0.0,
            },
            side_mm: 40.0,
        }],
        noise_sigma: 3.0,
        seed: 100 + record.cycle as u64,
        ..FrameSpec::default()
    })
}

/// Every file under `dir` (relative path, bytes), but those named in `leave_out` (wall
/// times, journals: what may differ between two runs of the same batch).
pub fn tree(dir: &Path, leave_out: &[&str]) -> std::collections::BTreeMap<PathBuf, Vec<u8>> {
    fn walk(
        root: &Path,
        dir: &Path,
        leave_out: &[&str],
        out: &mut std::collections::BTreeMap<PathBuf, Vec<u8>>,
    ) {
        for e in std::fs::read_dir(dir).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                walk(root, &p, leave_out, out);
            } else if !leave_out
                .iter()
                .any(|n| p.file_name().is_some_and(|f| f == *n))
            {
                out.insert(
                    p.strip_prefix(root).unwrap().to_path_buf(),
                    std::fs::read(&p).unwrap(),
                );
            }
        }
    }
    let mut out = std::collections::BTreeMap::new();
    walk(dir, dir, leave_out, &mut out);
    out
}

/// Asserts that `a` and `b` hold the same files with the same bytes, but `leave_out`.
pub fn assert_same_tree(a: &Path, b: &Path, leave_out: &[&str]) {
    let (ta, tb) = (tree(a, leave_out), tree(b, leave_out));
    assert_eq!(
        ta.keys().collect::<Vec<_>>(),
        tb.keys().collect::<Vec<_>>(),
        "{} and {} hold other files",
        a.display(),
        b.display()
    );
    for (k, v) in &ta {
        assert!(v == &tb[k], "{} differs", k.display());
    }
}
