//! Guards the hand-written stages against well-kept library implementations: the
//! two-peak threshold against imageproc's Otsu level, and the boundary trace against
//! imageproc's contour finding (Suzuki-Abe). A tracing bug (a skipped or doubled boundary
//! pixel, a wrong start, a lost diagonal step) or a threshold that drifts off the valley
//! shows up here before it shows up as a pose error.

use crate::util;

use std::collections::BTreeSet;
use twin::synthetic::draw;
use twin::vision::histogram::{Histogram, two_peak_threshold};
use twin::vision::search::find_blobs;
use util::{Conditions, three_part_frame};

fn conditions(gain: f64, seed: u64) -> Conditions {
    Conditions {
        gain,
        scale_px_per_mm: 3.2,
        led_line_deg: 4.0,
        seed,
    }
}

#[test]
fn two_peak_threshold_segments_like_otsu() {
    for (k, gain) in [0.4, 1.0, 1.4].into_iter().enumerate() {
        let (img, _) = draw(&three_part_frame(25.0, 17.0, conditions(gain, k as u64)));
        let ours = two_peak_threshold(&Histogram::of(&img, 1)).unwrap();
        let otsu = imageproc::contrast::otsu_level(&img);
        assert!(
            otsu > ours.background && otsu < ours.foreground,
            "gain {gain}: otsu {otsu} {ours:?}"
        );
        let count = |t: u8| img.pixels().filter(|p| p.0[0] > t).count() as f64;
        let (a, b) = (count(ours.level), count(otsu));
        assert!(
            (a - b).abs() / b < 0.02,
            "gain {gain}: {a} vs {b} foreground pixels"
        );
    }
}

#[test]
fn boundary_trace_matches_imageproc_contours() {
    for (k, rot) in [0.0, 13.0, 45.0, 71.0].into_iter().enumerate() {
        let (img, _) = draw(&three_part_frame(25.0, rot, conditions(1.0, 10 + k as u64)));
        let t = two_peak_threshold(&Histogram::of(&img, 1)).unwrap().level;
        let binary = image::GrayImage::from_fn(img.width(), img.height(), |x, y| {
            image::Luma([if img.get_pixel(x, y).0[0] > t { 255 } else { 0 }])
        });
        let theirs: Vec<BTreeSet<[u32; 2]>> = imageproc::contours::find_contours::<u32>(&binary)
            .into_iter()
            .filter(|c| c.border_type == imageproc::contours::BorderType::Outer)
            .map(|c| c.points.iter().map(|p| [p.x, p.y]).collect())
            .collect();
        let ours = find_blobs(&img, t);
        assert_eq!(ours.len(), theirs.len(), "rotation {rot}");
        for blob in &ours {
            let set: BTreeSet<[u32; 2]> = blob.boundary.iter().copied().collect();
            assert!(
                theirs.contains(&set),
                "rotation {rot}: boundary at {:?} differs",
                blob.bbox_px
            );
        }
    }
}
