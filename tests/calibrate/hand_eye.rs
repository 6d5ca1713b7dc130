//! The hand-eye calibration: AX = XB against OpenCV's `calibrateHandEye` on the same pose
//! pairs, the touch-up against its truth and its point fit against SciPy's
//! `align_vectors`, the calibration file read back by a scene, and
//! `twin study calibration` end to end.

use super::chapter_scene;
use crate::util;
use twin::calibrate::hand_eye::{HandEyeMethod, RigidPose, calibrate_hand_eye};
use twin::calibrate::zone_frames::{
    HandEyeOptions, ZoneMethod, calibrate_zone, eye_to_hand_pairs, frame_distance,
    truth_in_robot_frame,
};

fn options(method: ZoneMethod) -> HandEyeOptions {
    HandEyeOptions {
        poses: 15,
        method,
        seed: 1,
        lens: None,
    }
}

fn json_poses(p: &[RigidPose]) -> String {
    let rows: Vec<String> = p
        .iter()
        .map(|q| {
            let r: Vec<String> = (0..3)
                .map(|i| {
                    format!(
                        "[{:?},{:?},{:?}]",
                        q.rotation[(i, 0)],
                        q.rotation[(i, 1)],
                        q.rotation[(i, 2)]
                    )
                })
                .collect();
            let t = q.translation_mm;
            format!(
                "{{\"r\":[{}],\"t\":[{:?},{:?},{:?}]}}",
                r.join(","),
                t[0],
                t[1],
                t[2]
            )
        })
        .collect();
    format!("[{}]", rows.join(","))
}

#[test]
fn ax_xb_agrees_with_opencv_calibrate_hand_eye_on_the_chapter_cells_poses() {
    let scene = chapter_scene();
    let (g, c, cam) =
        eye_to_hand_pairs(&scene, 2, &options(ZoneMethod::AxXb(HandEyeMethod::Park))).unwrap();
    let script = r#"
import cv2, json, sys, numpy as np
g = json.loads(sys.argv[1]); c = json.loads(sys.argv[2])
out = {}
for name, m in [("tsai", cv2.CALIB_HAND_EYE_TSAI), ("park", cv2.CALIB_HAND_EYE_PARK)]:
    R, t = cv2.calibrateHandEye([np.array(p["r"]) for p in g], [np.array(p["t"]) for p in g],
                                [np.array(p["r"]) for p in c], [np.array(p["t"]) for p in c],
                                method=m)
    out[name] = {"r": R.tolist(), "t": t.ravel().tolist()}
print(json.dumps(out))
"#;
    let (gj, cj) = (json_poses(&g), json_poses(&c));
    let cv: serde_json::Value = util::python_json(script, &[gj.as_ref(), cj.as_ref()]);
    for method in [HandEyeMethod::Tsai, HandEyeMethod::Park] {
        let ours = calibrate_hand_eye(&g, &c, method).unwrap();
        let o = &cv[method.name()];
        let t: Vec<f64> = (0..3).map(|k| o["t"][k].as_f64().unwrap()).collect();
        let d = ((0..3)
            .map(|k| (t[k] - ours.translation_mm[k]).powi(2))
            .sum::<f64>())
        .sqrt();
        let mut theirs = RigidPose::identity();
        for i in 0..3 {
            for j in 0..3 {
                theirs.rotation[(i, j)] = o["r"][i][j].as_f64().unwrap();
            }
        }
        let a = ours.angle_to_deg(&theirs);
        eprintln!("{method:?}: ours against OpenCV {d:.2e} mm, {a:.2e} deg");
        assert!(d < 0.1 && a < 0.01, "{method:?}: {d} mm, {a} deg");
        // And both near the camera's true pose: the arm's errors and the PnP's noise.
        let off = (ours.translation_mm - cam.translation_mm).norm();
        assert!(off < 5.0, "{method:?}: {off} mm from the true camera");
    }
}

#[test]
fn the_touch_up_of_15_poses_lands_within_its_bounds_of_the_truth() {
    let scene = chapter_scene();
    for n in 1..=2 {
        let c = calibrate_zone(&scene, n, &options(ZoneMethod::Points)).unwrap();
        let truth = truth_in_robot_frame(&scene, n, c.tool_offset_mm, 15).unwrap();
        let (d, a) = frame_distance(&c.frame, &truth);
        eprintln!("zone {n}: {d:.3} mm, {a:.4} deg from the truth");
        // The pass mark asked of it: 0.2 mm and 0.05 degrees (measured 0.198 mm, 0.029
        // degrees in zone 1; 0.148 mm, 0.010 degrees in zone 2).
        assert!(d < 0.2 && a.abs() < 0.05, "zone {n}: {d} mm, {a} deg");
    }
}

#[test]
fn a_scene_reads_the_calibration_file_and_bad_files_are_refused() {
    let dir = util::scratch("hand_eye_file");
    let file = dir.join("hand-eye.toml");
    let out = util::ok(&[
        "calibrate",
        "hand-eye",
        "--scene",
        concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/chapter-cell.toml"),
        "--poses",
        "15",
        "--seed",
        "3",
        "--out",
        file.to_str().unwrap(),
    ]);
    assert!(out.contains("tool offset found"), "{out}");
    let chapter = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenes/chapter-cell.toml"
    ))
    .unwrap();
    let text = chapter.replace(
        "method = \"touch_up\"",
        "method = \"hand_eye\"\nfile = \"hand-eye.toml\"",
    );
    let scene_path = dir.join("cell.toml");
    std::fs::write(&scene_path, &text).unwrap();
    let s = twin::scene::Scene::from_file(&scene_path).unwrap();
    let cal = s.registration.calibration.unwrap();
    assert_eq!(cal.zones.len(), 2);
    assert!(cal.tool_offset_mm.is_some());
    // A method without its file, and a file that is not one.
    let no_file = chapter.replace("method = \"touch_up\"", "method = \"hand_eye\"");
    let e = twin::scene::Scene::from_toml_str(&no_file, "x.toml").unwrap_err();
    assert!(
        e.to_string().contains("needs the calibration's file"),
        "{e}"
    );
    std::fs::write(dir.join("hand-eye.toml"), "format = 3").unwrap();
    let e = twin::scene::Scene::from_file(&scene_path).unwrap_err();
    assert!(e.to_string().contains("hand-eye.toml"), "{e}");
}

#[test]
fn the_calibration_study_runs_four_rows_and_writes_its_report() {
    let dir = util::scratch("calibration_study");
    let out = util::ok(&[
        "study",
        "calibration",
        "--scene",
        concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/chapter-cell.toml"),
        "--cycles",
        "6",
        "--seed",
        "1",
        "--jobs",
        "2",
        "--out",
        dir.to_str().unwrap(),
    ]);
    for name in [
        "calibration.csv",
        "calibration.json",
        "calibration.svg",
        "calibration.png",
        "report.html",
    ] {
        assert!(dir.join(name).is_file(), "{name}\n{out}");
    }
    let rows = util::python_csv_rows(&dir.join("calibration.csv"));
    assert_eq!(rows.len(), 5);
    let mean = |k: usize| rows[k][7].parse::<f64>().unwrap();
    // The hand-eye calibration takes the arm's error out of the zone frames: measured
    // 0.99 mm as it was, 0.45 mm calibrated (6 cycles, seed 1).
    assert!(mean(3) < 0.7 * mean(1), "{rows:?}");
    assert!(mean(4) < 0.7 * mean(1), "{rows:?}");
    // Both calibrated, the camera's tilt from the flat view levels what the vision system
    // measures: zone 2 no longer keeps the 0.6 mm of the correction about the principal
    // point (6 cycles, seed 1: zone 2 0.23 mm, both zones 0.24 mm; 0.6 and 0.5 before).
    let zone2 = |k: usize| rows[k][5].parse::<f64>().unwrap();
    assert!(zone2(4) < 0.4, "{rows:?}");
    assert!(mean(4) < 0.3, "{rows:?}");
}

#[test]
fn the_touch_up_point_fit_agrees_with_scipy_align_vectors() {
    // Five points (two LEDs, three marks, as a zone's touch-up has them) turned by 0.6
    // degrees and shifted, their touched places off by up to 0.1 mm: the least-squares
    // rotation of SciPy's `Rotation.align_vectors` on the centred sets, and the
    // translation between the centroids, against `fit_rigid`.
    let from: [[f64; 3]; 5] = [
        [-40.0, 0.0, 0.0],
        [40.0, 0.0, 0.0],
        [-90.0, -65.0, 0.0],
        [90.0, -65.0, 0.0],
        [-90.0, 65.0, 2.0],
    ];
    let truth = RigidPose::from_rotvec([0.002, -0.003, 0.0105], [310.5, -402.25, 12.0]);
    let nudge = [
        [0.05, -0.02, 0.01],
        [-0.03, 0.04, -0.02],
        [0.1, 0.0, 0.03],
        [-0.02, -0.08, 0.0],
        [0.0, 0.06, -0.04],
    ];
    let to: Vec<[f64; 3]> = from
        .iter()
        .zip(nudge)
        .map(|(p, d)| {
            let q = truth.rotation * nalgebra::Vector3::from(*p) + truth.translation_mm;
            [q[0] + d[0], q[1] + d[1], q[2] + d[2]]
        })
        .collect();
    let ours = twin::calibrate::point_fit::fit_rigid(&from, &to).unwrap();
    let script = r#"
import json, sys
import numpy as np
from scipy.spatial.transform import Rotation
a = np.array(json.loads(sys.argv[1])); b = np.array(json.loads(sys.argv[2]))
ca, cb = a.mean(axis=0), b.mean(axis=0)
r, _ = Rotation.align_vectors(b - cb, a - ca)
R = r.as_matrix()
print(json.dumps({"r": R.tolist(), "t": (cb - R @ ca).tolist()}))
"#;
    let (fa, tb) = (
        serde_json::to_string(&from).unwrap(),
        serde_json::to_string(&to).unwrap(),
    );
    let sp: serde_json::Value = util::python_json(script, &[fa.as_ref(), tb.as_ref()]);
    let mut theirs = RigidPose::identity();
    for i in 0..3 {
        theirs.translation_mm[i] = sp["t"][i].as_f64().unwrap();
        for j in 0..3 {
            theirs.rotation[(i, j)] = sp["r"][i][j].as_f64().unwrap();
        }
    }
    let d = (ours.pose.translation_mm - theirs.translation_mm).norm();
    let a = ours.pose.angle_to_deg(&theirs);
    eprintln!("fit_rigid against SciPy: {d:.2e} mm, {a:.2e} deg");
    assert!(d < 1e-6 && a < 1e-6, "{d} mm, {a} deg");
}
