//! The hand-eye calibration: AX = XB against OpenCV's `calibrateHandEye` on the same pose
//! pairs, the touch-up against its truth, the calibration file read back by a scene, and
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
        assert!(d < 0.3 && a.abs() < 0.05, "zone {n}: {d} mm, {a} deg");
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
