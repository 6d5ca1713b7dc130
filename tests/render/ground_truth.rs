//! Guards the ground truth against drifting from the rendered pixels: LED centres, the
//! px/mm scale, peg-top and hole centroids, the radiused square's orientation convention
//! (frames-and-poses.md) and the perspective correction from image to surface plane.

use crate::util;
use twin::cell::camera::render_zone;
use twin::render::{GroundTruth, PartKind, PartTruth};
use twin::scene::Scene;
use twin::shape::{Class, Shape};
use util::{blob_centroid, window_mean};

/// Zone-frame unit vectors in the image (per mm) from the LEDs.
fn axes(t: &GroundTruth) -> ([f64; 2], [f64; 2]) {
    let (a, b) = (t.leds_px[0], t.leds_px[1]);
    let d = [b[0] - a[0], b[1] - a[1]];
    let l = d[0].hypot(d[1]);
    let ex = [d[0] / l * t.scale_px_per_mm, d[1] / l * t.scale_px_per_mm];
    (ex, [-ex[1], ex[0]])
}

/// Zone mm of an image point taken as lying in the surface plane.
fn zone_mm(t: &GroundTruth, p: [f64; 2]) -> [f64; 2] {
    let (ex, ey) = axes(t);
    let s2 = t.scale_px_per_mm * t.scale_px_per_mm;
    let d = [p[0] - t.leds_px[0][0], p[1] - t.leds_px[0][1]];
    [
        (d[0] * ex[0] + d[1] * ex[1]) / s2,
        (d[0] * ey[0] + d[1] * ey[1]) / s2,
    ]
}

/// The perspective correction the recognizer can apply with the exposed intrinsics.
fn corrected_mm(t: &GroundTruth, part: &PartTruth) -> [f64; 2] {
    let pp = t.camera.principal_point_px;
    let k = (t.camera.surface_distance_mm - part.top_height_mm) / t.camera.surface_distance_mm;
    let ground = [
        pp[0] + (part.centroid_px[0] - pp[0]) * k,
        pp[1] + (part.centroid_px[1] - pp[1]) * k,
    ];
    zone_mm(t, ground)
}

#[test]
fn leds_and_scale_match_the_image() {
    let scene = Scene::default();
    for (zone, expect_scale) in [(1, 3.2), (2, 1600.0 / 560.0)] {
        let (img, t) = render_zone(&scene, zone, 9, 1.0).unwrap();
        assert!(
            (t.scale_px_per_mm - expect_scale).abs() < 1e-3,
            "{}",
            t.scale_px_per_mm
        );
        assert!(t.leds_px[0][0] < t.leds_px[1][0]);
        for led in t.leds_px {
            let (c, n) = blob_centroid(&img, led[0], led[1], 8.0, 245);
            assert!(
                (c[0] - led[0]).hypot(c[1] - led[1]) < 0.25,
                "zone {zone}: {c:?} vs {led:?}"
            );
            // The spec's LED test: the perimeter of the disc of equal area, 25-35 px.
            let perimeter = 2.0 * (std::f64::consts::PI * n as f64).sqrt();
            assert!((25.0..=35.0).contains(&perimeter), "perimeter {perimeter}");
        }
    }
}

#[test]
fn peg_tops_and_holes_are_where_the_truth_says() {
    let scene = Scene::default();
    for seed in [2, 8] {
        let (img, t) = render_zone(&scene, 1, seed, 1.0).unwrap();
        let pegs: Vec<_> = t.parts.iter().filter(|p| p.kind == PartKind::Peg).collect();
        assert_eq!(pegs.len(), 3);
        for p in pegs {
            assert!(p.fully_in_view);
            let top = window_mean(&img, p.centroid_px[0], p.centroid_px[1], 2);
            let s_top = scene.camera.focal_px.0 / (t.camera.surface_distance_mm - p.top_height_mm);
            let r = Shape::new(p.class, p.silhouette_size_mm).bounding_radius_mm() * s_top + 2.0;
            let (c, _) = blob_centroid(
                &img,
                p.centroid_px[0],
                p.centroid_px[1],
                r,
                (top * 0.85) as u8,
            );
            let err = (c[0] - p.centroid_px[0]).hypot(c[1] - p.centroid_px[1]);
            assert!(
                err < 0.5,
                "seed {seed} {}: blob {c:?} vs truth {:?}",
                p.class,
                p.centroid_px
            );
            let m = corrected_mm(&t, p);
            assert!(
                (m[0] - p.centroid_mm[0]).hypot(m[1] - p.centroid_mm[1]) < 0.01,
                "{m:?} vs {:?}",
                p.centroid_mm
            );
            match p.class {
                Class::Circle => assert_eq!(p.orientation_deg, None),
                Class::Square => assert!((0.0..90.0).contains(&p.orientation_deg.unwrap())),
                Class::RadiusedSquare => {
                    let phi = p.orientation_deg.unwrap();
                    assert!((0.0..360.0).contains(&phi));
                    // Along phi + 45 + k 90 (zone frame) lies the rounded corner for k = 0 and
                    // a sharp corner otherwise: 0.9 of the way to a sharp corner is inside
                    // the top face only for the sharp ones.
                    let (ex, ey) = axes(&t);
                    let shape = Shape::new(p.class, p.silhouette_size_mm);
                    let g = shape.centroid_mm();
                    // The centroid sits off the rounded corner, nearer the opposite one.
                    let sharp_mm = (shape.size_mm / 2.0 - g[0].abs()) * std::f64::consts::SQRT_2;
                    let k_top = s_top / t.scale_px_per_mm;
                    for k in 0..4 {
                        let a = (phi + 45.0 + 90.0 * k as f64).to_radians();
                        let d = 0.9 * sharp_mm * k_top;
                        let q = [
                            p.centroid_px[0] + d * (a.cos() * ex[0] + a.sin() * ey[0]),
                            p.centroid_px[1] + d * (a.cos() * ex[1] + a.sin() * ey[1]),
                        ];
                        let v = window_mean(&img, q[0], q[1], 1);
                        if k == 0 {
                            assert!(
                                v < top * 0.7,
                                "seed {seed}: rounded corner at {q:?} reads {v}"
                            );
                        } else {
                            assert!(
                                v > top * 0.8,
                                "seed {seed}: sharp corner {k} at {q:?} reads {v}"
                            );
                        }
                    }
                }
            }
        }
    }
    let (img, t) = render_zone(&scene, 2, 4, 1.0).unwrap();
    let holes: Vec<_> = t
        .parts
        .iter()
        .filter(|p| p.kind == PartKind::Hole)
        .collect();
    assert_eq!(holes.len(), scene.blocks.len());
    for (h, block) in holes.iter().zip(&scene.blocks) {
        assert!(h.fully_in_view);
        assert_eq!(h.class, block.class);
        if block.chamfer {
            continue;
        }
        // The dark hole mouth of a chamferless block lies inside the block top.
        let s_top = scene.camera.focal_px.0 / (t.camera.surface_distance_mm - h.top_height_mm);
        let r = Shape::new(h.class, h.silhouette_size_mm).bounding_radius_mm() * s_top + 1.5;
        let dark: Vec<[f64; 2]> = (0..img.height())
            .flat_map(|y| (0..img.width()).map(move |x| (x, y)))
            .filter(|&(x, y)| {
                let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
                (px - h.centroid_px[0]).hypot(py - h.centroid_px[1]) <= r
                    && img.get_pixel(x, y)[0] < 60
            })
            .map(|(x, y)| [x as f64 + 0.5, y as f64 + 0.5])
            .collect();
        let n = dark.len() as f64;
        let c = [
            dark.iter().map(|p| p[0]).sum::<f64>() / n,
            dark.iter().map(|p| p[1]).sum::<f64>() / n,
        ];
        let area_mm2 = n / (s_top * s_top);
        let expect = Shape::new(h.class, h.silhouette_size_mm).area_mm2();
        assert!(
            (area_mm2 - expect).abs() < 0.05 * expect,
            "{}: area {area_mm2} vs {expect}",
            h.class
        );
        let err = (c[0] - h.centroid_px[0]).hypot(c[1] - h.centroid_px[1]);
        assert!(
            err < 0.6,
            "{}: dark blob {c:?} vs truth {:?}",
            h.class,
            h.centroid_px
        );
    }
}

#[test]
fn orientation_follows_the_spec_convention() {
    // A radiused square turned by yaw (counter-clockwise seen from above, world frame):
    // image y points along world -y, so the zone angle runs the other way, and the
    // rounded corner at shape (+x, +y) gives phi = -yaw - 90 (mod 360).
    use glam::{Quat, Vec3};
    use twin::scene::snapshot::{BodyKind, BodyPose, Snapshot};
    let scene = Scene::default();
    let zone = scene.zone(1).unwrap();
    for yaw_deg in [0.0f64, 30.0, 100.0, 250.0] {
        let snap = Snapshot {
            time_s: 0.0,
            belt_speed_mm_s: 0.0,
            bodies: vec![BodyPose {
                kind: BodyKind::Peg {
                    shape: Shape::new(Class::RadiusedSquare, 25.0),
                    length_mm: 40.0,
                },
                position_mm: Vec3::new(10.0, -200.0, 80.0),
                rotation: Quat::from_rotation_z(yaw_deg.to_radians() as f32),
                velocity_mm_s: Vec3::ZERO,
            }],
        };
        let t = twin::render::truth::ground_truth(&scene, 1, zone, &snap);
        let phi = t.parts[0].orientation_deg.unwrap();
        let expect = (-yaw_deg - 90.0).rem_euclid(360.0);
        let err = Class::RadiusedSquare
            .orientation_error_deg(phi, expect)
            .unwrap();
        assert!(err.abs() < 1e-3, "yaw {yaw_deg}: phi {phi} vs {expect}");
        // Centroid: LED A is at (-25, -262) on the belt plane; zone +Y is world -y.
        let c = t.parts[0].centroid_mm;
        assert!(
            (c[0] - 35.0).abs() < 1e-3 && (c[1] - -62.0).abs() < 1e-3,
            "{c:?}"
        );
    }
}
