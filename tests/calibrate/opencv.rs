//! The twin's calibration and detectors against OpenCV's (`cv2.calibrateCamera`,
//! `findChessboardCorners` + `cornerSubPix`, `findCirclesGrid`), through the venv's python.

use super::views;
use crate::util::{python_json, scratch};
use twin::calibrate::detect::detect;
use twin::calibrate::target::TargetPattern;
use twin::calibrate::zhang::{CalibrationOptions, INTRINSIC_NAMES, calibrate};

const CALIBRATE: &str = r#"
import json, sys
import numpy as np, cv2
d = json.load(open(sys.argv[1]))
obj = [np.array(d["object"], np.float32) for _ in d["views"]]
img = [np.array(v, np.float32).reshape(-1, 1, 2) for v in d["views"]]
crit = (cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 500, 1e-15)
rms, K, dist, rv, tv, si, se, pve = cv2.calibrateCameraExtended(
    obj, img, tuple(d["size"]), None, None, flags=cv2.CALIB_FIX_K3, criteria=crit)
dist = dist.ravel()
print(json.dumps({"rms": rms, "p": [K[0, 0], K[1, 1], K[0, 2], K[1, 2], *dist[:4]],
                  "se": si.ravel()[:8].tolist()}))
"#;

const DETECT: &str = r#"
import json, sys
import cv2
d = json.load(open(sys.argv[1]))
out = []
for f in d["frames"]:
    g = cv2.imread(f, cv2.IMREAD_GRAYSCALE)
    size = (d["cols"], d["rows"])
    if d["pattern"] == "checker":
        ok, c = cv2.findChessboardCorners(g, size)
        if ok:
            crit = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_COUNT, 100, 0.0001)
            c = cv2.cornerSubPix(g, c, (5, 5), (-1, -1), crit)
    else:
        ok, c = cv2.findCirclesGrid(g, size, flags=cv2.CALIB_CB_ASYMMETRIC_GRID)
    out.append(c.reshape(-1, 2).tolist() if ok else None)
print(json.dumps(out))
"#;

fn against_opencv_calibration(pattern: TargetPattern) {
    let (target, views) = views(pattern);
    let found: Vec<Vec<[f64; 2]>> = views
        .iter()
        .map(|v| detect(&v.image, target).unwrap())
        .collect();
    let size = views[0].truth.camera.image_size_px;
    let ours = calibrate(&found, target, size, CalibrationOptions::default()).unwrap();
    let dir = scratch(&format!("calibrate-opencv-{}", pattern.name()));
    let input = dir.join("points.json");
    let object: Vec<[f64; 3]> = target.points_mm();
    std::fs::write(
        &input,
        serde_json::json!({"object": object, "views": found, "size": size}).to_string(),
    )
    .unwrap();
    #[derive(serde::Deserialize)]
    struct Cv {
        rms: f64,
        p: Vec<f64>,
        se: Vec<f64>,
    }
    let cv: Cv = python_json(CALIBRATE, &[input.as_os_str()]);
    let got = ours.intrinsics();
    eprintln!(
        "{}: RMS ours {:.5}, OpenCV {:.5}",
        pattern.name(),
        ours.rms_px,
        cv.rms
    );
    for i in 0..8 {
        eprintln!(
            "{} {:>2}: ours {:>13.6e} (se {:.2e}), OpenCV {:>13.6e} (se {:.2e})",
            pattern.name(),
            INTRINSIC_NAMES[i],
            got[i],
            ours.std_errors[i],
            cv.p[i],
            cv.se[i]
        );
        assert!(
            (got[i] - cv.p[i]).abs() <= 0.01 * cv.p[i].abs(),
            "{}: ours {} OpenCV {}",
            INTRINSIC_NAMES[i],
            got[i],
            cv.p[i]
        );
        // The same minimum and the same Jacobian: the same standard errors.
        assert!(
            (ours.std_errors[i] / cv.se[i] - 1.0).abs() < 0.05,
            "{}",
            INTRINSIC_NAMES[i]
        );
    }
    assert!((ours.rms_px - cv.rms).abs() < 1e-4 * cv.rms.max(1e-3) + 1e-6);
}

fn against_opencv_detector(pattern: TargetPattern) {
    let (target, views) = views(pattern);
    let dir = scratch(&format!("calibrate-detect-{}", pattern.name()));
    let frames: Vec<String> = views
        .iter()
        .map(|v| {
            let p = dir.join(format!("view-{:02}.png", v.truth.view));
            v.image.save(&p).unwrap();
            p.display().to_string()
        })
        .collect();
    let input = dir.join("frames.json");
    std::fs::write(
        &input,
        serde_json::json!({"frames": frames, "pattern": pattern.name(),
                           "rows": target.rows, "cols": target.cols})
        .to_string(),
    )
    .unwrap();
    let cv: Vec<Option<Vec<[f64; 2]>>> = python_json(DETECT, &[input.as_os_str()]);
    let (mut compared, mut worst, mut sum, mut n) = (0, 0.0f64, 0.0, 0);
    for (v, theirs) in views.iter().zip(&cv) {
        let Some(theirs) = theirs else { continue };
        compared += 1;
        let ours = detect(&v.image, target).unwrap();
        assert_eq!(ours.len(), theirs.len());
        for t in theirs {
            let d = ours
                .iter()
                .map(|o| (o[0] - t[0]).hypot(o[1] - t[1]))
                .fold(f64::INFINITY, f64::min);
            worst = worst.max(d);
            sum += d;
            n += 1;
        }
    }
    eprintln!(
        "{}: OpenCV found the target in {compared} of {} views; ours within {:.4} px mean, \
         {worst:.4} px at most",
        pattern.name(),
        views.len(),
        sum / n.max(1) as f64
    );
    assert!(
        compared >= 15,
        "OpenCV found the target in {compared} views"
    );
    assert!(worst < 0.1, "{worst} px");
}

#[test]
fn checker_calibration_agrees_with_opencv() {
    against_opencv_calibration(TargetPattern::Checker);
}

#[test]
fn dot_grid_calibration_agrees_with_opencv() {
    against_opencv_calibration(TargetPattern::Circles);
}

#[test]
fn checker_corners_agree_with_opencv_corner_sub_pix() {
    against_opencv_detector(TargetPattern::Checker);
}

#[test]
fn dot_centres_agree_with_opencv_find_circles_grid() {
    against_opencv_detector(TargetPattern::Circles);
}
