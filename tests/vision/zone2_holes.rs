//! Guards zone 2: the pieces to find there are the holes of the female blocks, dark
//! shapes inside bright block tops. On drawn frames, with dark-hole polarity, each hole
//! must be found, classed by its shape, and located within the zone-1 bounds (centroid
//! <= 0.15 mm, orientation <= 1 degree), under the three light levels, also where only
//! the fallback threshold parts the tops. On rendered frames of the default cell, the
//! six holes must be found over seeds and light gains, and in the frames that once lost
//! them.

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

/// Regression: zone 2 lost all six holes in about one frame in fifteen ("threshold: none",
/// then `$ERR#2,VISION,no part found in the zone` in 17 of 300 random cycles). The cause:
/// the threshold below the block tops took the nearest peak of the every-8th-pixel
/// histogram as the tops' lower mode, and in these frames that peak was a bump of the
/// block sides, a percent of the samples, that no valley parts from the tops; the valley
/// test failed and no level was left. The first two are the frames a user found
/// (`twin render --zone 2 --seed 44 --light-gain 0.5`, seed 43 at 0.6); the others failed
/// in the sweep below before the fix.
#[test]
fn regression_zone_2_frames_whose_histogram_had_a_bump_below_the_tops() {
    let scene = twin::scene::Scene::default();
    let cal = twin::cell::calibration::zone_calibration(&scene, 2).unwrap();
    for (seed, gain) in [(44, 0.5), (43, 0.6), (6, 0.6), (14, 0.45), (27, 1.5)] {
        let (img, truth) = twin::cell::camera::render_zone(&scene, 2, seed, gain).unwrap();
        let rec = recognize(&img, &cal);
        let in_view = truth.parts.iter().filter(|p| p.fully_in_view).count();
        assert_eq!(
            in_view, 6,
            "seed {seed} gain {gain}: the scene shows six holes"
        );
        assert_eq!(
            rec.pieces.len(),
            6,
            "seed {seed} gain {gain}: {:?}; {:?}",
            rec.threshold,
            rec.why_no_piece()
        );
        let t = rec.threshold.unwrap();
        assert_eq!(t.rule, twin::vision::histogram::ThresholdRule::Valley);
    }
}

/// The light gains of the zone-2 sweep: the scene's own range (0.5-1.5) and just below it.
const SWEEP_GAINS: [f64; 5] = [0.45, 0.5, 0.6, 1.0, 1.5];

/// Zone 2 of the default cell rendered over seeds and light gains: the six holes must be
/// found in every frame, each classed right and within the rendered-frame bounds of
/// zone 2 (0.3 mm, 1.5 degrees: those of `render_recognition`). `TWIN_ZONE2_SEEDS`
/// widens the sweep (the full measurement is 200 seeds, 1,000 frames in about 30 s);
/// the suite's default is 40.
#[test]
fn zone_2_is_found_over_seeds_and_light_gains() {
    let seeds: u64 = std::env::var("TWIN_ZONE2_SEEDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(40);
    let scene = twin::scene::Scene::default();
    let cal = twin::cell::calibration::zone_calibration(&scene, 2).unwrap();
    let (mut worst_c, mut worst_a, mut frames) = (0.0f64, 0.0f64, 0);
    let mut failures = Vec::new();
    for seed in 1..=seeds {
        for gain in SWEEP_GAINS {
            let (img, truth) = twin::cell::camera::render_zone(&scene, 2, seed, gain).unwrap();
            let rec = recognize(&img, &cal);
            frames += 1;
            let in_view: Vec<_> = truth.parts.iter().filter(|p| p.fully_in_view).collect();
            if rec.pieces.len() != in_view.len() {
                failures.push(format!(
                    "seed {seed} gain {gain}: {} of {} holes (threshold {:?})",
                    rec.pieces.len(),
                    in_view.len(),
                    rec.threshold
                ));
                continue;
            }
            for p in &rec.pieces {
                let t = util::nearest_part(&in_view, p.centroid_px);
                let m = p.centroid_mm.unwrap();
                let e = (m[0] - t.centroid_mm[0]).hypot(m[1] - t.centroid_mm[1]);
                worst_c = worst_c.max(e);
                let a = match (p.orientation_deg, t.orientation_deg) {
                    (Some(a), Some(b)) => t.class.orientation_error_deg(a, b).unwrap().abs(),
                    _ => 0.0,
                };
                worst_a = worst_a.max(a);
                if p.class != t.class || e > 0.3 || a > 1.5 {
                    failures.push(format!(
                        "seed {seed} gain {gain}: {} hole as {}, {e:.3} mm, {a:.2} deg",
                        t.class, p.class
                    ));
                }
            }
        }
    }
    eprintln!(
        "zone 2 sweep: {frames} frames, {} failures, worst centroid error {worst_c:.3} mm, \
         worst orientation error {worst_a:.3} deg",
        failures.len()
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Blocks whose tops are barely brighter than a table lit with a steep gradient: their
/// mode and the table's run into one another, so the valley rule finds no level. The
/// LEDs are found, so zone 2 looks again at Otsu's three-class level and must find the
/// three holes there, each classed right and within the drawn-frame bounds above.
#[test]
fn holes_are_found_again_when_the_valley_rule_gives_no_level() {
    let cal = Calibration {
        polarity: Polarity::DarkHoles,
        ..Calibration::default()
    };
    let holes = [[40.0, 45.0], [105.0, 45.0], [70.0, 95.0]];
    let blocks = Class::ALL
        .iter()
        .zip(holes)
        .map(|(&class, c)| BlockSpec {
            hole: PartSpec {
                shape: Shape::new(class, 25.1),
                centroid_mm: c,
                orientation_deg: 17.0,
            },
            side_mm: 40.0,
        })
        .collect();
    let spec = FrameSpec {
        belt_grey: 60.0,
        block_grey: 85.0,
        gradient: [0.4, 0.3],
        noise_sigma: 6.0,
        blocks,
        seed: 7,
        ..FrameSpec::default()
    };
    let (img, truth) = draw(&spec);
    let hist = twin::vision::histogram::Histogram::of(&img, cal.histogram_stride_px);
    assert_eq!(
        twin::vision::histogram::brightest_mode_threshold(&hist),
        None,
        "the frame must defeat the valley rule to test the fallback"
    );
    let rec = recognize(&img, &cal);
    assert_eq!(
        rec.threshold.map(|t| t.rule),
        Some(twin::vision::histogram::ThresholdRule::OtsuThreeClass)
    );
    assert_eq!(rec.pieces.len(), 3, "{:?}", rec.rejected);
    let as_parts = twin::synthetic::FrameTruth {
        parts: truth.holes.clone(),
        ..truth.clone()
    };
    for (p, t) in util::match_truth(&rec.pieces, &as_parts) {
        assert_eq!(p.class, t.class);
        let m = p.centroid_mm.unwrap();
        let e = (m[0] - t.centroid_mm[0]).hypot(m[1] - t.centroid_mm[1]);
        eprintln!(
            "{} hole at the fallback level: centroid error {e:.3} mm",
            t.class
        );
        assert!(e <= 0.15, "{} hole: centroid error {e:.3} mm", t.class);
    }
}
