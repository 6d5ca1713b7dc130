//! The COCO object-detection format (<https://cocodataset.org/#format-data>) for a set's
//! frames: `images`, `annotations` (`bbox` `[x, y, width, height]`, polygon
//! `segmentation`, `area`, `category_id`, `iscrowd`) and `categories`, as pycocotools and
//! the usual detection tools load them. Each annotation also carries the part's pose from
//! ground truth (`pose`), an extra key those tools ignore.
//!
//! Coordinates are image pixels with pixel `i` spanning `[i, i + 1)`, as in COCO.

use super::TrueObject;
use crate::shape::Class;
use serde::{Deserialize, Serialize};

/// The whole file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Document {
    /// What the file is.
    pub info: Info,
    /// The frames.
    pub images: Vec<Image>,
    /// The parts in the frames.
    pub annotations: Vec<Annotation>,
    /// The three shape classes, with the CFD&POSE IDs as category ids.
    pub categories: Vec<Category>,
}

/// The `info` block.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Info {
    /// A line saying what the set is.
    pub description: String,
    /// The `twin` version that made it.
    pub version: String,
}

/// One frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Image {
    /// Unique id (the frame index + 1).
    pub id: u64,
    /// The PNG, relative to the COCO file.
    pub file_name: String,
    /// Width, px.
    pub width: u32,
    /// Height, px.
    pub height: u32,
    /// The light level of the frame (extra).
    pub light_gain: f64,
}

/// The ground-truth pose of an annotated part (extra key).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// Area centroid in the image, px.
    pub centroid_px: [f64; 2],
    /// Area centroid in the zone frame, mm.
    pub centroid_mm: [f64; 2],
    /// Orientation on the class's symmetry, degrees; `null` for a circle.
    pub orientation_deg: Option<f64>,
    /// Diameter or side of the silhouette, mm.
    pub size_mm: f64,
    /// Height of the silhouette above the zone's surface, mm.
    pub top_height_mm: f64,
}

/// One part of one frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Annotation {
    /// Unique id (1-based, in frame order).
    pub id: u64,
    /// The frame's id.
    pub image_id: u64,
    /// 1 circle, 2 square, 3 radiused square (the CFD&POSE ID).
    pub category_id: u8,
    /// One polygon `[x1, y1, x2, y2, ...]`, clipped to the image.
    pub segmentation: Vec<Vec<f64>>,
    /// The polygon's area, px².
    pub area: f64,
    /// `[x, y, width, height]` of the polygon, px.
    pub bbox: [f64; 4],
    /// Always 0: every annotation is one object.
    pub iscrowd: u8,
    /// Whether the image border cuts the part (extra).
    pub truncated: bool,
    /// The part's pose from ground truth (extra).
    pub pose: Pose,
}

/// One category.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Category {
    /// The CFD&POSE ID.
    pub id: u8,
    /// The class name.
    pub name: String,
    /// `peg` or `hole`.
    pub supercategory: String,
}

/// The categories of a set of pegs (zone 1) or holes (zone 2).
pub fn categories(zone: usize) -> Vec<Category> {
    Class::ALL
        .iter()
        .map(|c| Category {
            id: c.id(),
            name: c.name().to_string(),
            supercategory: if zone == 2 { "hole" } else { "peg" }.to_string(),
        })
        .collect()
}

fn round(v: f64, decimals: i32) -> f64 {
    let k = 10f64.powi(decimals);
    (v * k).round() / k
}

/// The annotation of one part of a `width` x `height` frame (ids left 0), or `None` when
/// nothing of it lies in the image.
pub fn annotate(object: &TrueObject, width: u32, height: u32) -> Option<Annotation> {
    let (w, h) = (width as f64, height as f64);
    let clipped = clip_to_rect(&object.polygon_px, w, h);
    let area = polygon_area(&clipped);
    if clipped.len() < 3 || area < 1.0 {
        return None;
    }
    let truncated = object
        .polygon_px
        .iter()
        .any(|p| p[0] < 0.0 || p[1] < 0.0 || p[0] > w || p[1] > h);
    let pts: Vec<[f64; 2]> = clipped
        .iter()
        .map(|p| [round(p[0], 2), round(p[1], 2)])
        .collect();
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in &pts {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    Some(Annotation {
        id: 0,
        image_id: 0,
        category_id: object.class.id(),
        segmentation: vec![pts.iter().flat_map(|p| [p[0], p[1]]).collect()],
        area: round(polygon_area(&pts), 2),
        bbox: [
            lo[0],
            lo[1],
            round(hi[0] - lo[0], 2),
            round(hi[1] - lo[1], 2),
        ],
        iscrowd: 0,
        truncated,
        pose: Pose {
            centroid_px: [
                round(object.centroid_px[0], 3),
                round(object.centroid_px[1], 3),
            ],
            centroid_mm: [
                round(object.centroid_mm[0], 3),
                round(object.centroid_mm[1], 3),
            ],
            orientation_deg: object.orientation_deg.map(|a| round(a, 3)),
            size_mm: round(object.size_mm, 4),
            top_height_mm: round(object.top_height_mm, 3),
        },
    })
}

/// The shoelace area of a polygon, px² (positive whatever the winding).
pub fn polygon_area(pts: &[[f64; 2]]) -> f64 {
    let mut a = 0.0;
    for i in 0..pts.len() {
        let (p, q) = (pts[i], pts[(i + 1) % pts.len()]);
        a += p[0] * q[1] - q[0] * p[1];
    }
    (a / 2.0).abs()
}

/// Clips a polygon to `[0, w] x [0, h]` (Sutherland-Hodgman; the outlines are convex).
fn clip_to_rect(pts: &[[f64; 2]], w: f64, h: f64) -> Vec<[f64; 2]> {
    // Each edge of the rectangle as (axis, bound, keep values below the bound).
    let edges = [(0, 0.0, false), (0, w, true), (1, 0.0, false), (1, h, true)];
    let mut out = pts.to_vec();
    for (axis, bound, below) in edges {
        let inside = |p: &[f64; 2]| {
            if below {
                p[axis] <= bound
            } else {
                p[axis] >= bound
            }
        };
        let input = std::mem::take(&mut out);
        for i in 0..input.len() {
            let (p, q) = (input[i], input[(i + 1) % input.len()]);
            let cross = |p: [f64; 2], q: [f64; 2]| {
                let t = (bound - p[axis]) / (q[axis] - p[axis]);
                [p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])]
            };
            match (inside(&p), inside(&q)) {
                (true, true) => out.push(q),
                (true, false) => out.push(cross(p, q)),
                (false, true) => {
                    out.push(cross(p, q));
                    out.push(q);
                }
                (false, false) => {}
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn object(polygon_px: Vec<[f64; 2]>) -> TrueObject {
        TrueObject {
            class: Class::Square,
            size_mm: 25.0,
            polygon_px,
            centroid_px: [0.0, 0.0],
            centroid_mm: [0.0, 0.0],
            orientation_deg: Some(0.0),
            top_height_mm: 40.0,
        }
    }

    #[test]
    fn a_square_inside_keeps_its_box_and_area() {
        let a = annotate(
            &object(vec![[10.0, 20.0], [50.0, 20.0], [50.0, 60.0], [10.0, 60.0]]),
            640,
            480,
        )
        .unwrap();
        assert_eq!(a.bbox, [10.0, 20.0, 40.0, 40.0]);
        assert_eq!(a.area, 1600.0);
        assert!(!a.truncated);
        assert_eq!(a.segmentation[0].len(), 8);
    }

    #[test]
    fn a_part_cut_by_the_border_is_clipped_and_marked() {
        let a = annotate(
            &object(vec![
                [-20.0, 20.0],
                [20.0, 20.0],
                [20.0, 60.0],
                [-20.0, 60.0],
            ]),
            640,
            480,
        )
        .unwrap();
        assert_eq!(a.bbox, [0.0, 20.0, 20.0, 40.0]);
        assert_eq!(a.area, 800.0);
        assert!(a.truncated);
        let outside = object(vec![[-90.0, 20.0], [-50.0, 20.0], [-50.0, 60.0]]);
        assert_eq!(annotate(&outside, 640, 480), None);
    }
}
