//! The drawn source: analytic frames of `crate::synthetic` under the vision tests'
//! conditions, with their exact truth.

use super::objects::{ARC_POINTS, TrueObject};
use super::{DatasetSpec, distance};
use crate::frame_json::FrameReport;
use crate::scene::Scene;
use crate::shape::Shape;
use crate::synthetic::{BlockSpec, FrameSpec, PartSpec, draw};
use image::GrayImage;
use rand::RngExt;
use rand_chacha::ChaCha8Rng;

/// A drawn frame: one part of each class in three slots of the nominal frame with some
/// jitter, at a random scale and LED line, with a light gradient and noise sigma 4. The
/// random draws come in the order of the generator before rendered sets existed (classes,
/// then each part's size, place and turn, then scale, LED line, light and gradient), so
/// that a drawn set of its arguments keeps its bytes (and `make model` its network).
pub(super) fn drawn(
    spec: &DatasetSpec,
    scene: &Scene,
    index: usize,
    seed: u64,
    rng: &mut ChaCha8Rng,
) -> (GrayImage, FrameReport, Vec<TrueObject>, f64) {
    let zone2 = spec.zone == 2;
    let mut classes = spec.shapes.clone();
    for i in (1..classes.len()).rev() {
        let j = rng.random_range(0..=i);
        classes.swap(i, j);
    }
    // Zone 2's blocks are larger than the pegs: wider slots, less jitter and a narrower
    // range of scales and LED lines keep them in the frame.
    let slots = if zone2 {
        [[40.0, 45.0], [105.0, 45.0], [70.0, 100.0]]
    } else {
        [[35.0, 40.0], [92.0, 42.0], [62.0, 86.0]]
    };
    let jitter = if zone2 { 2.0 } else { 4.0 };
    let specs: Vec<PartSpec> = classes
        .iter()
        .zip(slots.iter().cycle())
        .map(|(&class, slot)| {
            let size = rng.random_range(spec.sizes_mm[0]..=spec.sizes_mm[1]);
            let centroid_mm = [
                slot[0] + rng.random_range(-jitter..=jitter),
                slot[1] + rng.random_range(-jitter..=jitter),
            ];
            let turn = rng.random_range(0.0..360.0);
            PartSpec {
                shape: Shape::new(class, size),
                centroid_mm,
                orientation_deg: if spec.orientations_deg.is_empty() {
                    turn
                } else {
                    spec.orientations_deg[index % spec.orientations_deg.len()]
                },
            }
        })
        .collect();
    let (scale, line) = if zone2 {
        (rng.random_range(2.9..=3.2), rng.random_range(-4.0..=4.0))
    } else {
        (rng.random_range(2.9..=3.5), rng.random_range(-10.0..=10.0))
    };
    let light_gain = rng.random_range(spec.light_gain[0]..=spec.light_gain[1]);
    let gradient = [rng.random_range(-0.3..=0.3), rng.random_range(-0.3..=0.3)];
    let clearance = scene.block_geometry.clearance_mm.0;
    let frame = FrameSpec {
        scale_px_per_mm: scale,
        led_line_deg: line,
        light_gain,
        gradient,
        noise_sigma: 4.0,
        parts: if zone2 { Vec::new() } else { specs.clone() },
        blocks: if zone2 {
            specs
                .iter()
                .map(|p| BlockSpec {
                    hole: PartSpec {
                        shape: Shape::new(p.shape.class, p.shape.size_mm + clearance),
                        ..*p
                    },
                    side_mm: 40.0,
                })
                .collect()
        } else {
            Vec::new()
        },
        seed,
        ..FrameSpec::default()
    };
    let (image, truth) = draw(&frame);
    let listed = if zone2 { &truth.holes } else { &truth.parts };
    let report = FrameReport::of_truth(&truth, listed, frame.width_px, frame.height_px, 0.0);
    let objects = frame
        .parts
        .iter()
        .chain(frame.blocks.iter().map(|b| &b.hole))
        .filter_map(|p| {
            let (s, c) = p.orientation_deg.to_radians().sin_cos();
            let g = p.shape.centroid_mm();
            let polygon_px: Vec<[f64; 2]> = p
                .shape
                .outline_mm(ARC_POINTS)
                .iter()
                .map(|q| {
                    let d = [q[0] - g[0], q[1] - g[1]];
                    frame.zone_to_px([
                        p.centroid_mm[0] + c * d[0] - s * d[1],
                        p.centroid_mm[1] + s * d[0] + c * d[1],
                    ])
                })
                .collect();
            let t = listed.iter().find(|t| {
                t.class == p.shape.class && distance(t.centroid_mm, p.centroid_mm) < 1e-6
            })?;
            Some(TrueObject {
                class: p.shape.class,
                size_mm: p.shape.size_mm,
                polygon_px,
                centroid_px: t.centroid_px,
                centroid_mm: t.centroid_mm,
                orientation_deg: t.orientation_deg,
                top_height_mm: 0.0,
            })
        })
        .collect();
    (image, report, objects, light_gain)
}
