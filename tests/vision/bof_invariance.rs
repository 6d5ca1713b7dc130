//! Guards the rotation, scale and translation invariance of the boundary object function
//! (chapter 6.3.7 and 7.1) and the separation of the classes: if the BOF start drifts
//! off the orientation, or the normalisation stops removing scale, the same part would
//! look different at another pose and the classifier would lose its margin.

use twin::shape::{Class, Shape};
use twin::synthetic::{FrameSpec, PartSpec, draw};
use twin::vision::bof::BOF_LEN;
use twin::vision::classify::{bof_distance, bof_max_difference, prototype_bof};
use twin::vision::{Calibration, recognize};

fn bofs_of(class: Class) -> Vec<[f64; BOF_LEN]> {
    let mut out = Vec::new();
    for k in 0..18 {
        let size = [20.0, 25.0, 30.0][k % 3];
        let spec = FrameSpec {
            scale_px_per_mm: 2.9 + 0.6 * (k as f64 / 17.0),
            led_line_deg: -10.0 + 20.0 * ((k * 7 % 18) as f64 / 17.0),
            noise_sigma: 4.0,
            parts: vec![PartSpec {
                shape: Shape::new(class, size),
                centroid_mm: [35.0 + 5.0 * (k % 7) as f64, 45.0 + 4.0 * (k % 5) as f64],
                orientation_deg: 20.0 * k as f64 + 3.0,
            }],
            seed: 100 + k as u64,
            ..FrameSpec::default()
        };
        let (img, _) = draw(&spec);
        let rec = recognize(&img, &Calibration::default());
        assert_eq!(rec.pieces.len(), 1, "{class} pose {k}");
        out.push(rec.pieces[0].descriptor.bof);
    }
    out
}

#[test]
fn bof_is_invariant_and_classes_are_apart() {
    let all: Vec<(Class, Vec<[f64; BOF_LEN]>)> =
        Class::ALL.iter().map(|&c| (c, bofs_of(c))).collect();
    let mut worst_within = 0.0f64;
    for (class, bofs) in &all {
        for a in bofs {
            for b in bofs {
                worst_within = worst_within.max(bof_max_difference(a, b));
            }
            // Against the class's exact prototype, too.
            let d = bof_max_difference(a, &prototype_bof(*class));
            assert!(d <= 0.05, "{class}: {d:.4} from its prototype");
        }
    }
    assert!(
        worst_within <= 0.05,
        "same shape, other pose: BOFs differ by {worst_within:.4}"
    );
    let mut nearest_between = f64::INFINITY;
    let mut nearest_between_max = f64::INFINITY;
    let mut farthest_within = 0.0f64;
    for (i, (_, a)) in all.iter().enumerate() {
        for (j, (_, b)) in all.iter().enumerate() {
            for x in a {
                for y in b {
                    if i == j {
                        farthest_within = farthest_within.max(bof_distance(x, y));
                    } else {
                        nearest_between = nearest_between.min(bof_distance(x, y));
                        nearest_between_max = nearest_between_max.min(bof_max_difference(x, y));
                    }
                }
            }
        }
    }
    eprintln!(
        "BOF max abs difference within a class {worst_within:.4}; between classes at least \
         {nearest_between_max:.4}. Mean abs distance within {farthest_within:.4}, between at least {nearest_between:.4}"
    );
    // The prototype classifier separates by the largest difference: there the margin is wide.
    assert!(
        nearest_between_max > 4.0 * worst_within,
        "classes must be clearly apart"
    );
    assert!(nearest_between > 2.0 * farthest_within);
}
