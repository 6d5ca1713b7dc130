//! The target's pose in the camera that the AX = XB calibration takes (`calibrate::pnp`,
//! on points undistorted by the twin's lens model) against OpenCV's `solvePnP` on the
//! same distorted pixels.

use crate::util::python_json;
use twin::calibrate::hand_eye::RigidPose;
use twin::calibrate::pnp::planar_pose;
use twin::render::camera::{distort, undistort};

/// The chapter cell's lens (`scenes/chapter-cell.toml`), and a 1600 px pinhole.
const LENS: [f64; 4] = [-0.08, 0.05, 0.0003, -0.0002];
const FOCAL_PX: f64 = 1600.0;
const CENTRE_PX: [f64; 2] = [320.0, 240.0];

const SOLVE_PNP: &str = r#"
import json, sys
import numpy as np, cv2
d = json.loads(sys.argv[1])
K = np.array([[d["f"], 0, d["c"][0]], [0, d["f"], d["c"][1]], [0, 0, 1]], np.float64)
ok, rv, tv = cv2.solvePnP(np.array(d["object"], np.float64), np.array(d["px"], np.float64),
                          K, np.array(d["k"], np.float64), flags=cv2.SOLVEPNP_ITERATIVE)
R, _ = cv2.Rodrigues(rv)
print(json.dumps({"ok": bool(ok), "r": R.tolist(), "t": tv.ravel().tolist()}))
"#;

#[test]
fn planar_pose_agrees_with_opencv_solve_pnp_through_the_chapter_lens() {
    // A 9 x 6 checker of 12 mm held 380 mm from the camera, turned and tilted as the
    // carried target is, its pixels nudged by up to 0.1 px (a fixed pattern, as a
    // detector leaves them) so that both solvers minimise a residual, not find an exact fit.
    let truth = RigidPose::from_rotvec([0.2, -0.15, 0.7], [-20.0, 15.0, 380.0]);
    let object: Vec<[f64; 3]> = (0..6)
        .flat_map(|i| (0..9).map(move |j| [j as f64 * 12.0 - 48.0, i as f64 * 12.0 - 30.0, 0.0]))
        .collect();
    let px: Vec<[f64; 2]> = object
        .iter()
        .enumerate()
        .map(|(k, p)| {
            let q = truth.rotation * nalgebra::Vector3::from(*p) + truth.translation_mm;
            let [x, y] = distort(&LENS, q[0] / q[2], q[1] / q[2]);
            let nudge = |s: f64| 0.1 * (s * k as f64).sin();
            [
                CENTRE_PX[0] + FOCAL_PX * x + nudge(1.7),
                CENTRE_PX[1] + FOCAL_PX * y + nudge(2.3),
            ]
        })
        .collect();
    let seen: Vec<[f64; 2]> = px
        .iter()
        .map(|p| {
            undistort(
                &LENS,
                (p[0] - CENTRE_PX[0]) / FOCAL_PX,
                (p[1] - CENTRE_PX[1]) / FOCAL_PX,
            )
        })
        .collect();
    let ours = planar_pose(&object, &seen).expect("a pose");
    let arg = serde_json::json!({
        "object": object, "px": px, "f": FOCAL_PX, "c": CENTRE_PX, "k": LENS,
    })
    .to_string();
    let cv: serde_json::Value = python_json(SOLVE_PNP, &[arg.as_ref()]);
    assert!(cv["ok"].as_bool().unwrap());
    let mut theirs = RigidPose::identity();
    for i in 0..3 {
        theirs.translation_mm[i] = cv["t"][i].as_f64().unwrap();
        for j in 0..3 {
            theirs.rotation[(i, j)] = cv["r"][i][j].as_f64().unwrap();
        }
    }
    let d = (ours.translation_mm - theirs.translation_mm).norm();
    let a = ours.angle_to_deg(&theirs);
    let off = (ours.translation_mm - truth.translation_mm).norm();
    eprintln!("ours against solvePnP: {d:.2e} mm, {a:.2e} deg; against the truth {off:.3} mm");
    // They minimise the same residual in different spaces (undistorted normalised
    // coordinates, distorted pixels): a few micrometres apart.
    assert!(d < 0.01 && a < 1e-3, "{d} mm, {a} deg");
    assert!(off < 0.5, "{off} mm from the truth");
}
