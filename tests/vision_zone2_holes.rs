//! Guards zone 2 on drawn frames: the pieces to find there are the holes of the female
//! blocks, dark shapes inside bright block tops. With dark-hole polarity each hole must
//! be found, classed by its shape, and located within the zone-1 bounds (centroid
//! <= 0.15 mm, orientation <= 1 degree), under the three light levels.

use crate::util;

use twin::shape::{Class, Shape};
use twin::synthetic::{BlockSpec, FrameSpec, PartSpec, draw};
use twin::vision::{Calibration, Polarity, recognize};

#[test]
fn holes_of_the_female_blocks_are_located() {
    let cal = Calibration {
        polarity: Polarity::DarkHoles,
        ..Calibration::default()
    };
    let (mut worst_c, mut worst_a) = (0.0f64, 0.0f64);
    for (k, gain) in [0.4, 1.0, 1.4].into_iter().enumerate() {
        for rot in 0..4 {
            let holes = [[40.0, 45.0], [105.0, 45.0], [70.0, 95.0]];
            let blocks = Class::ALL
                .iter()
                .zip(holes)
                .enumerate()
                .map(|(i, (&class, c))| BlockSpec {
                    hole: PartSpec {
                        shape: Shape::new(class, 25.1),
                        centroid_mm: c,
                        orientation_deg: 23.0 * rot as f64 + 41.0 * i as f64,
                    },
                    side_mm: 40.0,
                })
                .collect();
            let spec = FrameSpec {
                light_gain: gain,
                gradient: [0.2, 0.1],
                noise_sigma: 4.0,
                led_line_deg: 3.0 * rot as f64 - 5.0,
                scale_px_per_mm: 2.9 + 0.13 * rot as f64,
                blocks,
                seed: 40 + (k * 4 + rot) as u64,
                ..FrameSpec::default()
            };
            let (img, truth) = draw(&spec);
            let rec = recognize(&img, &cal);
            assert!(rec.zone.is_some(), "gain {gain} rot {rot}");
            assert_eq!(
                rec.pieces.len(),
                3,
                "gain {gain} rot {rot}: {:?}",
                rec.rejected
            );
            let as_parts = twin::synthetic::FrameTruth {
                parts: truth.holes.clone(),
                ..truth.clone()
            };
            for (p, t) in util::match_truth(&rec.pieces, &as_parts) {
                assert_eq!(p.class, t.class, "gain {gain} rot {rot}");
                let m = p.centroid_mm.unwrap();
                let e = (m[0] - t.centroid_mm[0]).hypot(m[1] - t.centroid_mm[1]);
                worst_c = worst_c.max(e);
                assert!(e <= 0.15, "{} hole: centroid error {e:.3} mm", t.class);
                if let (Some(a), Some(b)) = (p.orientation_deg, t.orientation_deg) {
                    let err = t.class.orientation_error_deg(a, b).unwrap().abs();
                    worst_a = worst_a.max(err);
                    assert!(err <= 1.0, "{} hole: angle error {err:.2}", t.class);
                }
            }
        }
    }
    eprintln!(
        "zone 2 holes: worst centroid error {worst_c:.3} mm, worst angle error {worst_a:.3} deg"
    );
}
