//! The parts of a frame as ground truth knows them (outline polygons and poses), for the
//! COCO annotations.

use super::distance;
use crate::geometry::polygon_centroid;
use crate::render::CameraModel;
use crate::render::truth::GroundTruth;
use crate::scene::Scene;
use crate::scene::snapshot::{BodyKind, Snapshot};
use crate::shape::{Class, Shape};
use glam::Vec3;

/// A part of a frame as ground truth knows it: what the COCO file annotates.
#[derive(Clone, Debug, PartialEq)]
pub struct TrueObject {
    /// The class (of the peg, or of the hole's shape).
    pub class: Class,
    /// Diameter or side of the silhouette, mm (a hole's mouth, chamfer included).
    pub size_mm: f64,
    /// The top silhouette's outline in the image, px (pixel edges: pixel `i` spans
    /// `[i, i + 1)`), counter-clockwise in the zone frame.
    pub polygon_px: Vec<[f64; 2]>,
    /// The area centroid in the image, px.
    pub centroid_px: [f64; 2],
    /// The area centroid in the zone frame, mm.
    pub centroid_mm: [f64; 2],
    /// Orientation reduced on the class's symmetry, degrees; `None` for circles.
    pub orientation_deg: Option<f64>,
    /// Height of the silhouette above the zone's surface, mm.
    pub top_height_mm: f64,
}

/// Points per quarter turn of a curved outline in the COCO polygons (0.3% of the area
/// short of the true circle).
pub(super) const ARC_POINTS: usize = 8;

/// The outlines and poses of a rendered frame's parts, from its ground truth.
pub(super) fn rendered_objects(
    scene: &Scene,
    zone: usize,
    snapshot: &Snapshot,
    truth: &GroundTruth,
) -> Vec<TrueObject> {
    let Ok(z) = scene.zone(zone) else {
        return Vec::new();
    };
    let cam = CameraModel::at_zone(scene, z);
    let g = &scene.block_geometry;
    let mut objects = Vec::new();
    // The truth lists the parts in view in snapshot order, so each is matched to its body
    // by class and centroid.
    for body in &snapshot.bodies {
        let (shape, origin_local, offset): (Shape, Vec3, [f64; 2]) = match body.kind {
            BodyKind::Peg { shape, length_mm } => {
                let gc = shape.centroid_mm();
                // Shape-frame points are taken from the area centroid (the body origin).
                (shape, Vec3::new(0.0, 0.0, length_mm as f32 / 2.0), gc)
            }
            BodyKind::Block { hole, chamfer } => {
                let mouth = g.mouth_mm(hole.size_mm, chamfer);
                // The block frame is under the hole's bounding-square centre.
                (
                    Shape::new(hole.class, mouth),
                    Vec3::new(0.0, 0.0, g.height_mm.0 as f32),
                    [0.0, 0.0],
                )
            }
            BodyKind::Target { .. } => continue,
        };
        let polygon_px: Vec<[f64; 2]> = shape
            .outline_mm(ARC_POINTS)
            .iter()
            .filter_map(|q| {
                let local = origin_local
                    + Vec3::new((q[0] - offset[0]) as f32, (q[1] - offset[1]) as f32, 0.0);
                let w = body.position_mm + body.rotation * local;
                cam.project([w.x as f64, w.y as f64, w.z as f64])
            })
            .collect();
        let Some(part) = truth.parts.iter().find(|p| {
            p.class == shape.class && {
                let c = outline_centroid(&polygon_px);
                distance(c, p.centroid_px) < 1.0
            }
        }) else {
            continue;
        };
        objects.push(TrueObject {
            class: shape.class,
            size_mm: shape.size_mm,
            polygon_px,
            centroid_px: part.centroid_px,
            centroid_mm: part.centroid_mm,
            orientation_deg: part.orientation_deg,
            top_height_mm: part.top_height_mm,
        });
    }
    objects
}

/// The area centroid of a projected outline, or its vertex mean where it encloses no area
/// (a part seen edge-on still has a place to match).
pub(super) fn outline_centroid(pts: &[[f64; 2]]) -> [f64; 2] {
    polygon_centroid(pts, 0.5e-12).map_or_else(
        || {
            let n = pts.len().max(1) as f64;
            [
                pts.iter().map(|p| p[0]).sum::<f64>() / n,
                pts.iter().map(|p| p[1]).sum::<f64>() / n,
            ]
        },
        |(c, _)| c,
    )
}
