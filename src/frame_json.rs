//! The JSON of `docs/frames-and-poses.md`: what `twin recognize --json` prints,
//! and the ground truth of drawn (and later rendered) frames in the same schema.

use crate::render::truth::GroundTruth;
use crate::synthetic::{FrameTruth, TruthPart};
use crate::vision::classify::prototype_bof;
use crate::vision::{CfdPose, Recognition};
use serde::{Deserialize, Serialize};

/// One frame's report, field for field the spec's object.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FrameReport {
    /// Frame size.
    pub image: ImageSize,
    /// LED A and LED B centres, px; `null` without a zone frame.
    pub leds_px: Option<[[f64; 2]; 2]>,
    /// Scale on the LED plane, px/mm; `null` without a zone frame.
    pub scale_px_per_mm: Option<f64>,
    /// The recognised parts in scan order.
    pub pieces: Vec<PieceReport>,
    /// Blobs left out, with the reason.
    pub rejected: Vec<RejectedReport>,
    /// Time the recognition took; `null` in ground-truth files.
    pub timing_us: Option<Timing>,
}

/// Frame width and height, px.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ImageSize {
    /// Width, px.
    pub width: u32,
    /// Height, px.
    pub height: u32,
}

/// One part of the report.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PieceReport {
    /// `circle`, `square` or `radiused_square`.
    pub class: String,
    /// The classifier's confidence (1 in ground truth).
    pub confidence: f64,
    /// Area centroid, px.
    pub centroid_px: [f64; 2],
    /// Area centroid in the zone frame, mm; `null` without a zone frame.
    pub centroid_mm: Option<[f64; 2]>,
    /// Orientation on the class's symmetry, degrees; `null` for circles.
    pub orientation_deg: Option<f64>,
    /// Bounding box `[x0, y0, x1, y1)`, px.
    pub bbox_px: [u32; 4],
    /// Area, px.
    pub area_px: u64,
    /// The 185 CFD&POSE values; Xc and Yc are `null` without a zone frame.
    pub descriptor: Vec<Option<f64>>,
}

/// One blob left out.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RejectedReport {
    /// `touches_border` or `noise`.
    pub reason: String,
    /// Bounding box `[x0, y0, x1, y1)`, px.
    pub bbox_px: [u32; 4],
    /// Area, px.
    pub area_px: u64,
}

impl RejectedReport {
    /// A truth part that the frame border cuts, listed as the recognizer would list it.
    fn cut_by_border(bbox_px: [u32; 4], area_px: u64) -> Self {
        RejectedReport {
            reason: crate::vision::RejectReason::TouchesBorder
                .name()
                .to_string(),
            bbox_px,
            area_px,
        }
    }
}

/// Timing of one recognition.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Timing {
    /// Wall time of the whole pipeline, µs.
    pub total: u64,
}

fn round(v: f64, decimals: i32) -> f64 {
    let k = 10f64.powi(decimals);
    (v * k).round() / k
}

fn round2(p: [f64; 2], decimals: i32) -> [f64; 2] {
    [round(p[0], decimals), round(p[1], decimals)]
}

fn descriptor_values(d: &CfdPose) -> Vec<Option<f64>> {
    d.values()
        .into_iter()
        .map(|v| v.map(|x| round(x, 4)))
        .collect()
}

/// One ground-truth piece: its exact pose, confidence 1, the prototype BOF.
fn true_piece(
    class: crate::shape::Class,
    centroid_px: [f64; 2],
    centroid_mm: Option<[f64; 2]>,
    orientation_deg: Option<f64>,
    height_mm: f64,
    bbox_px: [u32; 4],
    area_px: u64,
) -> PieceReport {
    let d = CfdPose::new(
        prototype_bof(class),
        centroid_mm,
        orientation_deg.unwrap_or(0.0),
        height_mm,
        Some(class),
    );
    PieceReport {
        class: class.name().to_string(),
        confidence: 1.0,
        centroid_px: round2(centroid_px, 3),
        centroid_mm: centroid_mm.map(|c| round2(c, 3)),
        orientation_deg: orientation_deg.map(|a| round(a, 3)),
        bbox_px,
        area_px,
        descriptor: descriptor_values(&d),
    }
}

impl FrameReport {
    /// The report of a recognition that took `total_us`, its numbers rounded as the spec
    /// prints them.
    pub fn of_recognition(rec: &Recognition, total_us: u64) -> Self {
        FrameReport::of_recognition_at(rec, total_us, round)
    }

    /// The report of a recognition with every number as computed: what `twin recognize
    /// --plugin` answers, so that the cell reads back the very poses the built-in eye
    /// gives (a rounding to 3 decimals here and to the wire's 2 there would differ).
    pub fn exact_of_recognition(rec: &Recognition, total_us: u64) -> Self {
        FrameReport::of_recognition_at(rec, total_us, |v, _| v)
    }

    fn of_recognition_at(rec: &Recognition, total_us: u64, round: fn(f64, i32) -> f64) -> Self {
        let round2 = |p: [f64; 2], d: i32| [round(p[0], d), round(p[1], d)];
        FrameReport {
            image: ImageSize {
                width: rec.width_px,
                height: rec.height_px,
            },
            leds_px: rec
                .zone
                .map(|z| [round2(z.led_a_px, 3), round2(z.led_b_px, 3)]),
            scale_px_per_mm: rec.zone.map(|z| round(z.scale_px_per_mm, 5)),
            pieces: rec
                .pieces
                .iter()
                .map(|p| PieceReport {
                    class: p.class.name().to_string(),
                    confidence: round(p.confidence, 4),
                    centroid_px: round2(p.centroid_px, 3),
                    centroid_mm: p.centroid_mm.map(|c| round2(c, 3)),
                    orientation_deg: p.orientation_deg.map(|a| round(a, 3)),
                    bbox_px: p.bbox_px,
                    area_px: p.area_px,
                    descriptor: p
                        .descriptor
                        .values()
                        .into_iter()
                        .map(|v| v.map(|x| round(x, 4)))
                        .collect(),
                })
                .collect(),
            rejected: rec
                .rejected
                .iter()
                .map(|r| RejectedReport {
                    reason: r.reason.name().to_string(),
                    bbox_px: r.bbox_px,
                    area_px: r.area_px,
                })
                .collect(),
            timing_us: Some(Timing { total: total_us }),
        }
    }

    /// The ground truth of a drawn frame, in the same schema: exact poses of `parts`
    /// (the frame's pegs in zone 1, its holes in zone 2), confidence 1, the prototype
    /// BOF as descriptor, no timing. Parts cut by the border are listed under
    /// `rejected`, as the recognizer would.
    pub fn of_truth(
        t: &FrameTruth,
        parts: &[TruthPart],
        width: u32,
        height: u32,
        part_height_mm: f64,
    ) -> Self {
        let mut pieces = Vec::new();
        let mut rejected = Vec::new();
        for p in parts {
            let area_px = p.area_px.round() as u64;
            if p.touches_border {
                rejected.push(RejectedReport::cut_by_border(p.bbox_px, area_px));
                continue;
            }
            pieces.push(true_piece(
                p.class,
                p.centroid_px,
                t.leds_px.map(|_| p.centroid_mm),
                p.orientation_deg,
                part_height_mm,
                p.bbox_px,
                area_px,
            ));
        }
        FrameReport {
            image: ImageSize { width, height },
            leds_px: t.leds_px.map(|l| [round2(l[0], 3), round2(l[1], 3)]),
            scale_px_per_mm: t.leds_px.map(|_| round(t.scale_px_per_mm, 5)),
            pieces,
            rejected,
            timing_us: None,
        }
    }

    /// The ground truth of a rendered frame, in the same schema: every part fully in view
    /// (pegs in zone 1, hole mouths in zone 2) with its exact pose, confidence 1 and the
    /// prototype BOF; parts cut by the border under `rejected`; no timing.
    pub fn of_render_truth(t: &GroundTruth) -> Self {
        let mut pieces = Vec::new();
        let mut rejected = Vec::new();
        let mut parts: Vec<_> = t.parts.iter().collect();
        // Scan order: top to bottom, then left to right, of each part's first pixel.
        parts.sort_by_key(|p| (p.bbox_px[1], p.bbox_px[0]));
        for p in parts {
            let area_px = p.area_px.round() as u64;
            if !p.fully_in_view {
                rejected.push(RejectedReport::cut_by_border(p.bbox_px, area_px));
                continue;
            }
            pieces.push(true_piece(
                p.class,
                p.centroid_px,
                Some(p.centroid_mm),
                p.orientation_deg,
                p.top_height_mm,
                p.bbox_px,
                area_px,
            ));
        }
        let [w, h] = t.camera.image_size_px;
        FrameReport {
            image: ImageSize {
                width: w,
                height: h,
            },
            leds_px: Some([round2(t.leds_px[0], 3), round2(t.leds_px[1], 3)]),
            scale_px_per_mm: Some(round(t.scale_px_per_mm, 5)),
            pieces,
            rejected,
            timing_us: None,
        }
    }
}
