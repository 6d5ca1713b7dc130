//! Guards the hand-written stages against well-kept library implementations: the
//! two-peak threshold against imageproc's Otsu level, zone 2's three-class Otsu fallback
//! against scikit-image's `threshold_multiotsu`, and the boundary trace against
//! imageproc's contour finding (Suzuki-Abe). A tracing bug (a skipped or doubled boundary
//! pixel, a wrong start, a lost diagonal step) or a threshold that drifts off the valley
//! shows up here before it shows up as a pose error.

use crate::util;

use std::collections::BTreeSet;
use twin::synthetic::draw;
use twin::vision::histogram::{Histogram, otsu_three_class_threshold, two_peak_threshold};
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

/// The three-class Otsu levels of scikit-image (`threshold_multiotsu`, classes 3, one bin
/// per grey level) name the last level of each lower class, as ours does: the upper one
/// must be ours exactly, on the sampled pixels of rendered zone-2 frames (holes, table,
/// tops, shadows and blur as the renderer makes them) and of a drawn zone-1 frame.
#[test]
fn three_class_otsu_matches_scikit_image() {
    let scene = twin::scene::Scene::default();
    let dir = util::scratch("three_class_otsu");
    let mut samples: Vec<(String, Vec<u8>)> = Vec::new();
    for (seed, gain) in [(1, 0.5), (44, 0.5), (7, 1.0), (27, 1.5)] {
        let (img, _) = twin::cell::camera::render_zone(&scene, 2, seed, gain).unwrap();
        samples.push((format!("zone 2 seed {seed} gain {gain}"), sampled(&img)));
    }
    let (img, _) = draw(&three_part_frame(25.0, 17.0, conditions(1.0, 3)));
    samples.push(("drawn zone 1".into(), sampled(&img)));
    let script = r#"
import json, sys
import numpy as np
from skimage.filters import threshold_multiotsu
out = []
for path in sys.argv[1:]:
    a = np.fromfile(path, dtype=np.uint8)
    out.append([int(t) for t in threshold_multiotsu(a, classes=3, nbins=256)])
print(json.dumps(out))
"#;
    let paths: Vec<_> = samples
        .iter()
        .enumerate()
        .map(|(k, (_, px))| {
            let p = dir.join(format!("{k}.u8"));
            std::fs::write(&p, px).unwrap();
            p
        })
        .collect();
    let args: Vec<&std::ffi::OsStr> = paths.iter().map(|p| p.as_os_str()).collect();
    let theirs: Vec<[u8; 2]> = util::python_json(script, &args);
    for ((what, px), [_, upper]) in samples.iter().zip(theirs) {
        let mut hist = Histogram { counts: [0; 256] };
        for &p in px {
            hist.counts[p as usize] += 1;
        }
        let ours = otsu_three_class_threshold(&hist).unwrap();
        assert_eq!(
            ours.level, upper,
            "{what}: ours {ours:?}, scikit-image {upper}"
        );
    }
}

/// The pixels zone 2's histogram counts: every 8th of every 8th row.
fn sampled(img: &image::GrayImage) -> Vec<u8> {
    let w = img.width() as usize;
    img.as_raw()
        .chunks_exact(w)
        .step_by(8)
        .flat_map(|row| row.iter().step_by(8).copied())
        .collect()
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
