//! Guards the recognition pipeline's accuracy on drawn frames across the whole matrix of
//! the foundation issue: three classes, 12 rotations, sizes 20/25/30 mm, light gains
//! 0.4/1.0/1.4 with a gradient, noise sigma 4, shadows, LED line turned up to 10 degrees
//! and scales 2.9-3.5 px/mm. A regression in any stage (LED frame, threshold, tracing,
//! centroid, orientation, BOF, prototypes) shows up here as a class, centroid or angle
//! error beyond the bounds.

use crate::util;

use twin::synthetic::draw;
use twin::vision::{Calibration, recognize};
use util::{Conditions, three_part_frame};

#[test]
fn every_class_size_rotation_and_light_is_recognised_within_bounds() {
    let cal = Calibration::default();
    let (mut worst_c, mut worst_a, mut n) = (0.0f64, 0.0f64, 0);
    let mut frames = 0u64;
    for (si, size) in [20.0, 25.0, 30.0].into_iter().enumerate() {
        for rot in 0..12 {
            for (gi, gain) in [0.4, 1.0, 1.4].into_iter().enumerate() {
                frames += 1;
                let k = (si * 36 + rot * 3 + gi) as f64;
                let c = Conditions {
                    gain,
                    scale_px_per_mm: 2.9 + 0.6 * ((k * 0.37) % 1.0),
                    led_line_deg: -10.0 + 20.0 * ((k * 0.61) % 1.0),
                    seed: frames,
                };
                let spec = three_part_frame(size, rot as f64 * 30.0 + 3.7, c);
                let (img, truth) = draw(&spec);
                let rec = recognize(&img, &cal);
                let zone = rec
                    .zone
                    .unwrap_or_else(|| panic!("no zone frame: {c:?} {:?}", rec.led_search));
                assert!(
                    (zone.scale_px_per_mm - c.scale_px_per_mm).abs() < 0.01,
                    "{c:?}"
                );
                assert_eq!(
                    rec.pieces.len(),
                    3,
                    "{c:?} size {size} rot {rot}: {:?}",
                    rec.rejected
                );
                for (p, t) in util::match_truth(&rec.pieces, &truth) {
                    assert_eq!(p.class, t.class, "{c:?} size {size} rot {rot}");
                    let m = p.centroid_mm.unwrap();
                    let e = ((m[0] - t.centroid_mm[0]).powi(2) + (m[1] - t.centroid_mm[1]).powi(2))
                        .sqrt();
                    worst_c = worst_c.max(e);
                    assert!(
                        e <= 0.15,
                        "centroid error {e:.3} mm: {} {c:?} size {size} rot {rot}",
                        t.class
                    );
                    if let (Some(a), Some(b)) = (p.orientation_deg, t.orientation_deg) {
                        let err = t.class.orientation_error_deg(a, b).unwrap().abs();
                        worst_a = worst_a.max(err);
                        assert!(
                            err <= 1.0,
                            "angle error {err:.2}: {} {a} vs {b} {c:?} size {size} rot {rot}",
                            t.class
                        );
                    }
                    n += 1;
                }
            }
        }
    }
    eprintln!(
        "{n} parts in {frames} frames: worst centroid error {worst_c:.3} mm, worst angle error {worst_a:.3} deg"
    );
}
