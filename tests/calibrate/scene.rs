//! The estimate in a scene: `twin calibrate camera`'s TOML appended to a scene parses, and
//! the recognizer then undistorts the LED centres and the centroids it measures.

use super::chapter_scene;
use twin::calibrate::CameraEstimate;
use twin::cell::calibration::zone_calibration;
use twin::scene::Scene;

/// The chapter cell's true lens as an estimate.
fn true_lens() -> CameraEstimate {
    let d = chapter_scene().camera.distortion.map(|k| k.0);
    CameraEstimate {
        image_size_px: [640, 480],
        fx_px: 1600.0,
        fy_px: 1600.0,
        cx_px: 319.5,
        cy_px: 239.5,
        k: [d[0], d[1], d[2], d[3], 0.0],
        std_errors: [0.0; 9],
        rms_px: 0.0,
        view_rms_px: Vec::new(),
        poses: Vec::new(),
        iterations: 0,
    }
}

#[test]
fn the_written_section_appended_to_a_scene_parses() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/chapter-cell.toml");
    let text = std::fs::read_to_string(path).unwrap() + "\n" + &true_lens().to_toml();
    let scene = Scene::from_toml_str(&text, "chapter+camera").unwrap();
    let cam = scene.recognizer.camera.expect("the section is read");
    assert_eq!(cam.distortion, true_lens().k);
    let cal = zone_calibration(&scene, 1).unwrap();
    assert!(cal.lens.is_some());
    // Without it nothing is known of the lens.
    assert!(
        zone_calibration(&chapter_scene(), 1)
            .unwrap()
            .lens
            .is_none()
    );
    // A calibration of another image size is refused, naming the key.
    let bad = text.replace("image_size_px = [640, 480]", "image_size_px = [1280, 960]");
    let e = Scene::from_toml_str(&bad, "bad").unwrap_err().to_string();
    assert!(e.contains("image_size_px"), "{e}");
}

#[test]
fn the_recognizer_undistorts_what_it_measures() {
    let plain = chapter_scene();
    let calibrated = twin::calibrate::scene_with_estimate(&plain, &true_lens());
    let (frame, _) = twin::cell::camera::render_zone(&plain, 1, 3, 1.0).unwrap();
    let a = twin::vision::recognize(&frame, &zone_calibration(&plain, 1).unwrap());
    let b = twin::vision::recognize(&frame, &zone_calibration(&calibrated, 1).unwrap());
    assert_eq!(a.pieces.len(), b.pieces.len());
    assert!(!a.pieces.is_empty());
    let (za, zb) = (a.zone.unwrap(), b.zone.unwrap());
    // The LEDs lie 62 mm off the axis (about 200 px): the lens pulls them in by about
    // k1 r^3 f, a pixel, and the zone frame's scale follows.
    let moved = (za.scale_px_per_mm - zb.scale_px_per_mm).abs();
    assert!(moved > 1e-4 && moved < 0.05, "{moved}");
    for (p, q) in a.pieces.iter().zip(&b.pieces) {
        assert_eq!(
            p.centroid_px, q.centroid_px,
            "the measured pixels are the same"
        );
        let (m, n) = (p.centroid_mm.unwrap(), q.centroid_mm.unwrap());
        let d = (m[0] - n[0]).hypot(m[1] - n[1]);
        assert!(d > 1e-4 && d < 1.0, "{d} mm");
    }
}
