//! Guards the recognition pipeline on rendered frames (lavapipe): pegs of each class in
//! zone 1 under three light levels and several poses and positions, and the holes of the
//! female blocks in zone 2, must be classed 100% right and located within 0.3 mm and
//! 1.5 degrees of the ground truth, with the perspective correction from the scene's
//! camera. A light change must move the histogram, not the poses. Breaks when the
//! renderer, the truth or the pipeline drift apart (side walls taken for tops, shadows
//! taken for holes, LEDs missed, the perspective correction off).

use twin::cell::camera::render_zone;
use twin::render::truth::GroundTruth;
use twin::scene::{Scene, Surface};
use twin::vision::perspective::Pinhole;
use twin::vision::{Calibration, Polarity, Recognition, recognize};

fn calibration(scene: &Scene, zone: usize, truth: &GroundTruth) -> Calibration {
    let z = scene.zone(zone).unwrap();
    let height = match z.surface {
        Surface::Conveyor => scene.pegs.length_mm.0,
        Surface::Table => scene.block_geometry.height_mm.0,
    };
    Calibration {
        polarity: if zone == 2 {
            Polarity::DarkHoles
        } else {
            Polarity::BrightPieces
        },
        camera: Some(Pinhole {
            focal_px: truth.camera.focal_px,
            principal_px: truth.camera.principal_point_px,
        }),
        part_height_mm: height,
        ..Calibration::default()
    }
}

/// Checks every piece against the truth part nearest it; returns the worst errors.
fn check(rec: &Recognition, truth: &GroundTruth, what: &str) -> (f64, f64) {
    let in_view: Vec<_> = truth.parts.iter().filter(|p| p.fully_in_view).collect();
    assert!(
        rec.zone.is_some(),
        "{what}: no zone frame ({:?})",
        rec.led_search
    );
    assert_eq!(
        rec.pieces.len(),
        in_view.len(),
        "{what}: {:?}",
        rec.rejected
    );
    let (mut wc, mut wa) = (0.0f64, 0.0f64);
    for p in &rec.pieces {
        let t = crate::util::nearest_part(&in_view, p.centroid_px);
        assert_eq!(p.class, t.class, "{what}");
        let m = p.centroid_mm.unwrap();
        let e = (m[0] - t.centroid_mm[0]).hypot(m[1] - t.centroid_mm[1]);
        assert!(e <= 0.3, "{what}: {} centroid error {e:.3} mm", t.class);
        wc = wc.max(e);
        if let (Some(a), Some(b)) = (p.orientation_deg, t.orientation_deg) {
            let err = t.class.orientation_error_deg(a, b).unwrap().abs();
            assert!(
                err <= 1.5,
                "{what}: {} orientation error {err:.2} deg",
                t.class
            );
            wa = wa.max(err);
        }
    }
    (wc, wa)
}

#[test]
fn pegs_in_zone_1_are_recognised_within_bounds() {
    let scene = Scene::default();
    let (mut wc, mut wa, mut n) = (0.0f64, 0.0f64, 0);
    for seed in 1..=5u64 {
        for gain in [0.5, 1.0, 1.4] {
            let (img, truth) = render_zone(&scene, 1, seed, gain).unwrap();
            let rec = recognize(&img, &calibration(&scene, 1, &truth));
            let (c, a) = check(&rec, &truth, &format!("zone 1 seed {seed} gain {gain}"));
            (wc, wa, n) = (wc.max(c), wa.max(a), n + rec.pieces.len());
        }
    }
    eprintln!(
        "zone 1: {n} pegs, worst centroid error {wc:.3} mm, worst orientation error {wa:.3} deg"
    );
}

#[test]
fn holes_in_zone_2_are_located_within_bounds() {
    let scene = Scene::default();
    let (mut wc, mut wa, mut n) = (0.0f64, 0.0f64, 0);
    for seed in 1..=2u64 {
        for gain in [0.5, 1.0, 1.4] {
            let (img, truth) = render_zone(&scene, 2, seed, gain).unwrap();
            let rec = recognize(&img, &calibration(&scene, 2, &truth));
            let (c, a) = check(&rec, &truth, &format!("zone 2 seed {seed} gain {gain}"));
            (wc, wa, n) = (wc.max(c), wa.max(a), n + rec.pieces.len());
        }
    }
    eprintln!(
        "zone 2: {n} holes, worst centroid error {wc:.3} mm, worst orientation error {wa:.3} deg"
    );
}

#[test]
fn light_level_moves_the_histogram_not_the_pose() {
    let scene = Scene::default();
    let (dim, truth) = render_zone(&scene, 1, 3, 0.5).unwrap();
    let (bright, _) = render_zone(&scene, 1, 3, 1.4).unwrap();
    let cal = calibration(&scene, 1, &truth);
    let (a, b) = (recognize(&dim, &cal), recognize(&bright, &cal));
    let (ta, tb) = (a.threshold.unwrap(), b.threshold.unwrap());
    assert!(
        tb.foreground as i32 - ta.foreground as i32 > 40,
        "{ta:?} {tb:?}"
    );
    assert!(tb.level > ta.level + 20, "{ta:?} {tb:?}");
    assert_eq!(a.pieces.len(), b.pieces.len());
    for (p, q) in a.pieces.iter().zip(&b.pieces) {
        assert_eq!(p.class, q.class);
        let (m, n) = (p.centroid_mm.unwrap(), q.centroid_mm.unwrap());
        assert!((m[0] - n[0]).hypot(m[1] - n[1]) < 0.1, "{m:?} {n:?}");
        if let (Some(x), Some(y)) = (p.orientation_deg, q.orientation_deg) {
            assert!(p.class.orientation_error_deg(x, y).unwrap().abs() < 0.3);
        }
    }
}
