//! The camera's tilt from a view of the target lying flat on the table, and the levelling
//! it gives the recognizer, against OpenCV (`cv2.solvePnP` on the same detected points,
//! `cv2.undistortPoints` with the tilt as its rectifying rotation), through the venv.

use super::{chapter_scene, views};
use crate::util::{ok, python_json, scratch};
use twin::calibrate::detect::detect;
use twin::calibrate::target::TargetPattern;
use twin::calibrate::views::{ViewCamera, flat_target, flat_view};
use twin::calibrate::zhang::flat_view_tilt_deg;
use twin::render::camera::CameraModel;
use twin::vision::perspective::Lens;

const OPENCV: &str = r#"
import json, sys
import numpy as np, cv2
d = json.load(open(sys.argv[1]))
fx, fy, cx, cy = d["k"]
K = np.array([[fx, 0, cx], [0, fy, cy], [0, 0, 1]], np.float64)
dist = np.array(d["dist"], np.float64)
obj = np.array(d["object"], np.float64)
img = np.array(d["points"], np.float64).reshape(-1, 1, 2)
ok, rvec, tvec = cv2.solvePnP(obj, img, K, dist, flags=cv2.SOLVEPNP_ITERATIVE)
R, _ = cv2.Rodrigues(rvec)
n = R[:, 2] * (1 if R[2, 2] > 0 else -1)
tilt = [float(np.degrees(np.arcsin(-n[1]))), float(np.degrees(np.arctan2(n[0], n[2])))]
# The scene's convention: turned about x, then about the new y (R = Ry Rx).
ax, ay = np.radians(d["tilt"])
Rx = np.array([[1, 0, 0], [0, np.cos(ax), -np.sin(ax)], [0, np.sin(ax), np.cos(ax)]])
Ry = np.array([[np.cos(ay), 0, np.sin(ay)], [0, 1, 0], [-np.sin(ay), 0, np.cos(ay)]])
raw = np.array(d["raw"], np.float64).reshape(-1, 1, 2)
crit = (cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 100, 1e-15)
level = cv2.undistortPoints(raw, K, dist, R=(Ry @ Rx).T, P=K, criteria=crit).reshape(-1, 2)
print(json.dumps({"tilt": tilt, "levelled": level.tolist()}))
"#;

#[derive(serde::Deserialize)]
struct Cv {
    tilt: [f64; 2],
    levelled: Vec<[f64; 2]>,
}

#[test]
fn the_flat_views_tilt_and_the_levelling_agree_with_opencv() {
    let scene = chapter_scene();
    let zone = scene.zone(2).unwrap();
    let cam = CameraModel::at_zone(&scene, zone);
    let view_cam = ViewCamera::of(&cam);
    // The exact camera, so that what is compared is the tilt from the rendered, detected
    // flat view.
    let estimate = twin::calibrate::CameraEstimate {
        image_size_px: view_cam.image_size_px,
        fx_px: view_cam.fx_px,
        fy_px: view_cam.fy_px,
        cx_px: view_cam.cx_px,
        cy_px: view_cam.cy_px,
        k: view_cam.k,
        std_errors: [0.0; 9],
        rms_px: 0.0,
        view_rms_px: vec![],
        poses: vec![],
        iterations: 0,
    };
    let target = flat_target();
    let mut renderer = twin::render::Renderer::new().unwrap();
    let view = flat_view(&mut renderer, &scene, 2, &target, 1).unwrap();
    let points = detect(&view.image, &target).unwrap();
    let ours = flat_view_tilt_deg(&points, &target, &estimate).unwrap();
    // Where the LEDs and a block top project (OpenCV's pixels), to be levelled.
    let [a, b] = scene.led_centres_mm(zone);
    let raw: Vec<[f64; 2]> = [a, b, [-60.0, 192.0, 40.0], [60.0, 134.0, 40.0]]
        .iter()
        .map(|p| {
            let q = cam.project(*p).unwrap();
            [q[0] - 0.5, q[1] - 0.5]
        })
        .collect();
    let dir = scratch("calibrate-tilt-opencv");
    let input = dir.join("flat.json");
    let k = view_cam.k;
    std::fs::write(
        &input,
        serde_json::json!({
            "k": [view_cam.fx_px, view_cam.fy_px, view_cam.cx_px, view_cam.cy_px],
            "dist": [k[0], k[1], k[2], k[3], k[4]],
            "object": target.points_mm(),
            "points": points,
            "tilt": ours,
            "raw": raw,
        })
        .to_string(),
    )
    .unwrap();
    let cv: Cv = python_json(OPENCV, &[input.as_os_str()]);
    // solvePnP minimises the reprojection error where the homography's pose does not:
    // the two agree to a few thousandths of a degree on the same points.
    for i in 0..2 {
        assert!(
            (ours[i] - cv.tilt[i]).abs() < 0.01,
            "{ours:?} {:?}",
            cv.tilt
        );
    }
    // camera.tilt_deg = [0.3, -0.2].
    assert!(
        (ours[0] - 0.3).abs() < 0.05 && (ours[1] + 0.2).abs() < 0.05,
        "{ours:?}"
    );
    let lens = Lens {
        fx_px: view_cam.fx_px,
        fy_px: view_cam.fy_px,
        cx_px: view_cam.cx_px,
        cy_px: view_cam.cy_px,
        distortion: k,
        tilt_deg: Some(ours),
    };
    for (r, c) in raw.iter().zip(&cv.levelled) {
        // The recognizer's pixels are OpenCV's plus half a pixel.
        let l = lens.undistort_px([r[0] + 0.5, r[1] + 0.5]);
        let d = (l[0] - 0.5 - c[0]).hypot(l[1] - 0.5 - c[1]);
        assert!(d < 1e-5, "levelled {l:?} against OpenCV's {c:?}");
    }
    eprintln!("tilt: ours {ours:?}, OpenCV's solvePnP {:?}", cv.tilt);
}

#[test]
fn calibrate_camera_writes_the_tilt_of_a_flat_frame() {
    let (target, tilted) = views(TargetPattern::Circles);
    let dir = scratch("calibrate-camera-flat");
    let mut args: Vec<String> = vec!["calibrate".into(), "camera".into()];
    for (i, v) in tilted.iter().enumerate() {
        let path = dir.join(format!("view-{i:02}.png"));
        v.image.save(&path).unwrap();
        args.push(path.to_str().unwrap().into());
    }
    // The same target lying flat on the belt (zone 1, where the views were taken).
    let scene = chapter_scene();
    let mut renderer = twin::render::Renderer::new().unwrap();
    let flat = flat_view(&mut renderer, &scene, 1, target, 3).unwrap();
    let flat_path = dir.join("flat.png");
    flat.image.save(&flat_path).unwrap();
    let out_path = dir.join("camera.toml");
    for a in [
        "--pattern",
        "circles",
        "--flat",
        flat_path.to_str().unwrap(),
        "--out",
        out_path.to_str().unwrap(),
    ] {
        args.push(a.into());
    }
    let argv: Vec<&str> = args.iter().map(String::as_str).collect();
    let printed = ok(&argv);
    assert!(printed.contains("tilt from the flat view"), "{printed}");
    // The section, appended to the chapter's scene, gives the recognizer the tilt.
    let section = std::fs::read_to_string(&out_path).unwrap();
    let toml = format!("{}\n{section}", twin::scene::CHAPTER_CELL_TOML);
    let s = twin::scene::Scene::from_toml_str(&toml, "chapter-cell.toml").unwrap();
    let t = s.recognizer.camera.unwrap().tilt_deg.unwrap();
    // The default 60 x 85 mm grid reads the keystone less well than flat_target's.
    assert!(
        (t[0] - 0.3).abs() < 0.1 && (t[1] + 0.2).abs() < 0.1,
        "{t:?}\n{section}"
    );
    eprintln!("the CLI's tilt from the default grid: {t:?}");
}
