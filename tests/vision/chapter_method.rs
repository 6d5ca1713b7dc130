//! Guards `Method::Chapter`, the chapter's own centroid and orientation (eqs. 1-3),
//! against OpenCV and numpy, and measures what it costs against the twin's refined
//! estimates.
//!
//! Eq. (1) divides the sums of the piece's pixel indices by A, "the area or number of
//! pixels that composes the piece", and 6.3.5 sums every pixel run by run: its centroid
//! is the mean of the binarised piece's pixels, which OpenCV gives as the mean of the
//! foreground pixels inside an outline of `findContours` (`RETR_EXTERNAL`,
//! `CHAIN_APPROX_NONE`), filled by `drawContours`. Both tracings follow the outer border
//! of an 8-connected piece (OpenCV's outer borders are 8-connected, as the twin's Moore
//! trace is), so the traced pixel sets are equal, the enclosed pixels too, and the two
//! centroids agree to rounding: 1e-9 px, with no allowance for connectivity because
//! there is no difference of connectivity to allow for. The chord of eqs. (2)-(3) is brute-forced in numpy
//! over OpenCV's contour points, with the rule that `orientation::pixel_chord_deg`
//! documents (eq. (2) exactly, in integers, at the centroid's pixel): on the same points
//! and centroid, the same pair wins.
//!
//! Breaks when the Chapter method stops using eq. (1) (a sub-pixel or weighted centroid
//! creeps back in, for parts or LEDs), when its chord stops being the longest one through
//! the centroid, or when its orientation stops following that chord.

use crate::util;

use serde::Deserialize;
use std::path::Path;
use twin::shape::{Class, Shape};
use twin::synthetic::{BlockSpec, FrameSpec, PartSpec, draw};
use twin::vision::histogram::{Histogram, two_peak_threshold};
use twin::vision::orientation::pixel_chord_deg;
use twin::vision::search::find_blobs;
use twin::vision::{Calibration, Method, Polarity, Recognition, recognize};
use util::{Conditions, three_part_frame};

/// What the Python side needs: OpenCV's outlines, their centroid of eq. (1) and the
/// numpy chord through it, for every job. A job is a frame, a rule that makes it binary
/// (`above`: pixels brighter than `level`; else pixels no brighter than it), an optional
/// window to look in, the smallest filled area that counts, whether a piece is its own
/// pixels (eq. (1): a noise pixel inside an LED's core is not the LED's) or all that its
/// outline encloses (zone 2's hole with its lit walls, which the twin fills), and
/// optionally outlines to fill instead of OpenCV's own (the twin's, for zone 1's cut,
/// whose binary image stays inside the pipeline).
const OPENCV: &str = r#"
import json, sys
import numpy as np
import cv2

def chord_deg(pts, c):
    # pts: unique integer pixel indices sorted by (x, y); c: centroid in index units,
    # whose pixel is the one eq. (2) is taken at, exactly, in integers.
    P = pts.astype(np.int64)
    C = np.floor(c + 0.5).astype(np.int64)
    d = P[None, :, :] - P[:, None, :]
    len2 = (d ** 2).sum(-1)
    u = C[None, :] - P
    dx, dy = d[..., 0], d[..., 1]
    along = u[:, None, 0] * dx + u[:, None, 1] * dy
    cross = dx * u[:, None, 1] - dy * u[:, None, 0]
    n = len(P)
    ok = np.triu(np.ones((n, n), bool), 1) & (along > 0) & (along < len2) & (cross == 0)
    i, j = np.nonzero(ok)
    if len(i) == 0:
        return None
    l2 = len2[i, j]
    keep = l2 == l2.max()
    i, j = i[keep], j[keep]
    ang = np.degrees(np.arctan2(dy[i, j], dx[i, j])) % 180.0
    return float(ang.min())

def outline(points, offset):
    pts = np.unique(points.reshape(-1, 2) + offset, axis=0)
    return pts

out = []
for job in json.load(open(sys.argv[1])):
    img = cv2.imread(job["png"], cv2.IMREAD_GRAYSCALE)
    x0, y0, x1, y1 = job.get("window") or [0, 0, img.shape[1], img.shape[0]]
    crop = img[y0:y1, x0:x1]
    b = (crop > job["level"]) if job["above"] else (crop <= job["level"])
    b = b.astype(np.uint8)
    if job.get("outlines") is not None:
        contours = [np.array(o, np.int32).reshape(-1, 1, 2) - [x0, y0] for o in job["outlines"]]
    else:
        contours, _ = cv2.findContours(b, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    found = []
    for c in contours:
        mask = np.zeros_like(b)
        cv2.drawContours(mask, [c], -1, 1, thickness=-1)
        if job["own_pixels"]:
            mask &= b
        ys, xs = np.nonzero(mask)
        if len(xs) < job["min_area"]:
            continue
        centroid = np.array([xs.mean() + x0, ys.mean() + y0])
        pts = outline(c, [x0, y0])
        found.append({
            "centroid_px": (centroid + 0.5).tolist(),
            "area_px": int(len(xs)),
            "outline": pts.tolist(),
            "contour_mean_px": (pts.mean(0) + 0.5).tolist(),
            "chord_deg": chord_deg(pts, centroid),
        })
    out.append(found)
print(json.dumps(out))
"#;

/// One outline as OpenCV and numpy see it.
#[derive(Deserialize, Debug)]
struct Theirs {
    centroid_px: [f64; 2],
    area_px: u64,
    outline: Vec<[u32; 2]>,
    contour_mean_px: [f64; 2],
    chord_deg: Option<f64>,
}

/// One job of [`OPENCV`].
#[derive(serde::Serialize)]
struct Job {
    png: String,
    level: u8,
    above: bool,
    window: Option<[u32; 4]>,
    min_area: u64,
    own_pixels: bool,
    outlines: Option<Vec<Vec<[u32; 2]>>>,
}

fn opencv(dir: &Path, jobs: &[Job]) -> Vec<Vec<Theirs>> {
    let path = dir.join("jobs.json");
    std::fs::write(&path, serde_json::to_vec(jobs).unwrap()).unwrap();
    util::python_json(OPENCV, &[path.as_os_str()])
}

fn save(dir: &Path, name: &str, img: &image::GrayImage) -> String {
    let p = dir.join(name);
    img.save(&p).unwrap();
    p.to_string_lossy().into_owned()
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// Difference of two line directions, degrees in [0, 90].
fn line_diff_deg(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(180.0);
    d.min(180.0 - d)
}

fn chapter(cal: Calibration) -> Calibration {
    Calibration {
        method: Method::Chapter,
        ..cal
    }
}

fn zone1_frame(k: u64, gain: f64) -> FrameSpec {
    three_part_frame(
        25.0,
        11.0 + 23.0 * k as f64,
        Conditions {
            gain,
            scale_px_per_mm: 2.9 + 0.15 * k as f64,
            led_line_deg: 6.0 - 3.0 * k as f64,
            seed: 70 + k,
        },
    )
}

/// The chapter's steps on their own, on drawn zone-1 frames binarised at the chapter's
/// two-peak level (6.3.3): the traced boundary is OpenCV's contour, eq. (1) is the mean
/// of the pixels it encloses, and the chord through it is numpy's brute force.
#[test]
fn the_chapter_centroid_and_chord_are_opencvs() {
    let dir = util::scratch("chapter_vs_opencv");
    let mut jobs = Vec::new();
    let mut ours = Vec::new();
    for (k, gain) in [(0u64, 0.5), (1, 1.0), (2, 1.4), (3, 1.0)] {
        let (img, _) = draw(&zone1_frame(k, gain));
        let level = two_peak_threshold(&Histogram::of(&img, 1)).unwrap().level;
        // Parts only: the LEDs and the noise are far below 1000 px.
        let blobs: Vec<_> = find_blobs(&img, level)
            .into_iter()
            .filter(|b| b.area_px >= 1000)
            .collect();
        assert_eq!(blobs.len(), 3, "frame {k}");
        jobs.push(Job {
            png: save(&dir, &format!("z1_{k}.png"), &img),
            level,
            above: true,
            window: None,
            min_area: 1000,
            own_pixels: true,
            outlines: None,
        });
        ours.push(blobs);
    }
    let theirs = opencv(&dir, &jobs);
    let (mut worst_c, mut worst_a, mut worst_mean) = (0.0f64, 0.0f64, 0.0f64);
    for (k, (blobs, found)) in ours.iter().zip(&theirs).enumerate() {
        assert_eq!(blobs.len(), found.len(), "frame {k}");
        for b in blobs {
            let c = b.centroid_px();
            let t = found
                .iter()
                .min_by(|x, y| dist(x.centroid_px, c).total_cmp(&dist(y.centroid_px, c)))
                .unwrap();
            let mut set: Vec<[u32; 2]> = b.boundary.clone();
            set.sort_unstable();
            set.dedup();
            assert_eq!(set, t.outline, "frame {k}: boundary at {:?}", b.bbox_px);
            assert_eq!(b.area_px, t.area_px, "frame {k}");
            let e = dist(c, t.centroid_px);
            assert!(e < 1e-9, "frame {k}: centroid {c:?} vs {:?}", t.centroid_px);
            worst_c = worst_c.max(e);
            // The boundary pixels' own mean is not eq. (1): it weighs the outline by its
            // pixel density, which depends on the edge's direction.
            let n = set.len() as f64;
            let mean = set.iter().fold([0.0, 0.0], |m, p| {
                [
                    m[0] + (p[0] as f64 + 0.5) / n,
                    m[1] + (p[1] as f64 + 0.5) / n,
                ]
            });
            assert!(dist(mean, t.contour_mean_px) < 1e-9, "frame {k}");
            worst_mean = worst_mean.max(dist(mean, c));
            let a = pixel_chord_deg(&b.boundary, c).unwrap();
            let d = line_diff_deg(a, t.chord_deg.unwrap());
            assert!(d < 1e-9, "frame {k}: chord {a} vs numpy {:?}", t.chord_deg);
            worst_a = worst_a.max(d);
        }
    }
    eprintln!(
        "12 parts: eq. (1) vs OpenCV {worst_c:.1e} px, chord vs numpy {worst_a:.1e} deg; \
         boundary-pixel mean off eq. (1) by up to {worst_mean:.3} px"
    );
}

/// The whole pipeline under `Method::Chapter`: the LED centres of the zone frame are
/// eq. (1) over the pixels above GL 245; in zone 1 each part's centroid is eq. (1) over
/// the pixels of its cut and its chord is numpy's through it; in zone 2, at the frame's
/// threshold, each hole's centroid and chord are OpenCV's and numpy's; and the reported
/// orientation is the chord's (a corner of a square is 45 degrees off its edges).
#[test]
fn the_chapter_pipeline_uses_eq_1_and_the_chord_for_parts_and_leds() {
    let dir = util::scratch("chapter_pipeline_vs_opencv");
    let mut jobs = Vec::new();
    let mut recs: Vec<(String, Recognition)> = Vec::new();
    for (k, gain) in [(0u64, 0.5), (1, 1.0), (2, 1.4)] {
        let (img, _) = draw(&zone1_frame(k, gain));
        let rec = recognize(&img, &chapter(Calibration::default()));
        assert_eq!(rec.pieces.len(), 3, "zone 1 frame {k}");
        let png = save(&dir, &format!("z1_{k}.png"), &img);
        jobs.push(Job {
            png: png.clone(),
            level: 245,
            above: true,
            window: None,
            min_area: 10,
            own_pixels: true,
            outlines: None,
        });
        jobs.push(Job {
            png,
            level: 0,
            above: true,
            window: None,
            min_area: 1,
            own_pixels: true,
            outlines: Some(rec.pieces.iter().map(|p| p.boundary_px.clone()).collect()),
        });
        recs.push((format!("zone 1 frame {k}"), rec));
    }
    let cal2 = chapter(Calibration {
        polarity: Polarity::DarkHoles,
        ..Calibration::default()
    });
    for (k, gain) in [(0u64, 0.5), (1, 1.0), (2, 1.4)] {
        let holes = [[40.0, 45.0], [105.0, 45.0], [70.0, 95.0]];
        let blocks = Class::ALL
            .iter()
            .zip(holes)
            .enumerate()
            .map(|(i, (&class, c))| BlockSpec {
                hole: PartSpec {
                    shape: Shape::new(class, 25.1),
                    centroid_mm: c,
                    orientation_deg: 19.0 * k as f64 + 41.0 * i as f64 + 7.0,
                },
                side_mm: 40.0,
            })
            .collect();
        let spec = FrameSpec {
            light_gain: gain,
            gradient: [0.2, 0.1],
            noise_sigma: 4.0,
            led_line_deg: 3.0 * k as f64 - 4.0,
            scale_px_per_mm: 3.0 + 0.2 * k as f64,
            blocks,
            seed: 90 + k,
            ..FrameSpec::default()
        };
        let (img, truth) = draw(&spec);
        let rec = recognize(&img, &cal2);
        assert_eq!(rec.pieces.len(), 3, "zone 2 frame {k}: {:?}", rec.rejected);
        let level = rec.threshold.unwrap().level;
        let png = save(&dir, &format!("z2_{k}.png"), &img);
        for hole in &truth.holes {
            let [x0, y0, x1, y1] = hole.bbox_px;
            jobs.push(Job {
                png: png.clone(),
                level,
                above: false,
                window: Some([x0 - 4, y0 - 4, x1 + 4, y1 + 4]),
                min_area: 1000,
                own_pixels: false,
                outlines: None,
            });
        }
        recs.push((format!("zone 2 frame {k}"), rec));
    }
    let theirs = opencv(&dir, &jobs);
    let mut answers = theirs.iter();
    let (mut worst_c, mut worst_a, mut worst_led) = (0.0f64, 0.0f64, 0.0f64);
    for (what, rec) in &recs {
        let zone = rec.zone.unwrap_or_else(|| panic!("{what}: no zone frame"));
        let to_image = |deg: f64| (deg + zone.x_axis_deg()).rem_euclid(180.0);
        let found: Vec<&Theirs> = if what.starts_with("zone 1") {
            let leds = answers.next().unwrap();
            for led in [zone.led_a_px, zone.led_b_px] {
                let e = leds
                    .iter()
                    .map(|t| dist(t.centroid_px, led))
                    .fold(f64::INFINITY, f64::min);
                assert!(e < 1e-9, "{what}: LED at {led:?} is not eq. (1)'s ({e})");
                worst_led = worst_led.max(e);
            }
            answers.next().unwrap().iter().collect()
        } else {
            (0..3)
                .map(|_| {
                    let a = answers.next().unwrap();
                    a.iter().max_by_key(|t| t.area_px).unwrap()
                })
                .collect()
        };
        for p in &rec.pieces {
            let t = found
                .iter()
                .min_by(|x, y| {
                    dist(x.centroid_px, p.centroid_px)
                        .total_cmp(&dist(y.centroid_px, p.centroid_px))
                })
                .unwrap();
            let e = dist(p.centroid_px, t.centroid_px);
            assert!(e < 1e-9, "{what}: {} centroid {e}", p.class);
            worst_c = worst_c.max(e);
            let chord = to_image(p.chord_deg);
            let d = line_diff_deg(chord, t.chord_deg.unwrap());
            assert!(
                d <= 0.5,
                "{what}: {} chord {chord} vs {:?}",
                p.class,
                t.chord_deg
            );
            worst_a = worst_a.max(d);
            // The orientation is the chord's: corner = chord + k 90 degrees.
            let off = (p.raw_orientation_deg + 45.0 - p.chord_deg).rem_euclid(90.0);
            assert!(off.min(90.0 - off) < 1e-6, "{what}: {} off {off}", p.class);
        }
    }
    eprintln!(
        "pipeline under Chapter: LEDs {worst_led:.1e} px, parts {worst_c:.1e} px off eq. (1) \
         of OpenCV; chords {worst_a:.1e} deg off numpy"
    );
}

/// Angle errors |measured - truth| on the class's symmetry, per class.
#[derive(Default)]
struct Errors {
    by_class: std::collections::BTreeMap<&'static str, Vec<f64>>,
    /// Centroid errors, mm, of every part of these classes.
    centroid_mm: Vec<f64>,
}

impl Errors {
    fn add(&mut self, class: Class, err_deg: f64) {
        self.by_class
            .entry(class.name())
            .or_default()
            .push(err_deg.abs());
    }

    fn add_centroid(&mut self, measured: [f64; 2], truth: [f64; 2]) {
        self.centroid_mm.push(dist(measured, truth));
    }

    /// (mean, max) of the centroid errors, mm.
    fn centroid_stats(&self) -> (f64, f64) {
        let v = &self.centroid_mm;
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        (mean, v.iter().cloned().fold(0.0, f64::max))
    }

    /// (mean, max, count) of one class.
    fn stats(&self, class: Class) -> (f64, f64, usize) {
        let v = &self.by_class[class.name()];
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        (mean, v.iter().cloned().fold(0.0, f64::max), v.len())
    }
}

/// Squares and radiused squares drawn at 48 turns over 360 degrees (noise, gradient,
/// shadows, three scales), and rendered zone-1 frames of the default cell: the Chapter
/// method's angle errors are larger than the refined ones, in mean and in max, for both
/// classes, and stay within 15 degrees (a chord read wrong by a corner would be 90 off).
/// Eq. (2) taken exactly at the centroid's pixel admits only lines of small integer
/// steps near the diagonal, degrees apart. The radiused square's centroid lies off its
/// sharp diagonal, so its longest chord through the centroid runs from a sharp corner to
/// the opposite edge, about 2.5 degrees off the diagonal, and on one side of it the
/// chord shortens by only about a quarter of a pixel per degree (at 3.2 px/mm), so the
/// admitted lines there differ in length by fractions of a pixel: measured, up to 12
/// degrees off on these frames, against 2.5 for the square. Errors of the method, which
/// no refinement of the pixels removes.
#[test]
fn the_chapter_method_errs_more_in_angle_than_the_refined_one() {
    let mut refined = Errors::default();
    let mut chap = Errors::default();
    for turn in 0..24 {
        let base = turn as f64 * 15.0 + 3.3;
        let classes = [
            Class::Square,
            Class::RadiusedSquare,
            Class::RadiusedSquare,
            Class::Square,
        ];
        let parts = classes
            .iter()
            .zip([[35.0, 40.0], [100.0, 42.0], [40.0, 95.0], [105.0, 97.0]])
            .enumerate()
            .map(|(i, (&class, c))| PartSpec {
                shape: Shape::new(class, 25.0),
                centroid_mm: c,
                orientation_deg: base + 7.5 * (i / 2) as f64,
            })
            .collect();
        let spec = FrameSpec {
            scale_px_per_mm: [2.9, 3.2, 3.5][turn % 3],
            led_line_deg: (turn % 5) as f64 - 2.0,
            gradient: [0.3, -0.2],
            noise_sigma: 4.0,
            parts,
            seed: 300 + turn as u64,
            ..FrameSpec::default()
        };
        let (img, truth) = draw(&spec);
        for (cal, errs) in [
            (Calibration::default(), &mut refined),
            (chapter(Calibration::default()), &mut chap),
        ] {
            let rec = recognize(&img, &cal);
            assert_eq!(rec.pieces.len(), 4, "turn {turn}");
            for (p, t) in util::match_truth(&rec.pieces, &truth) {
                assert_eq!(p.class, t.class, "turn {turn} {:?}", cal.method);
                let e = t
                    .class
                    .orientation_error_deg(p.orientation_deg.unwrap(), t.orientation_deg.unwrap())
                    .unwrap();
                errs.add(t.class, e);
                errs.add_centroid(p.centroid_mm.unwrap(), t.centroid_mm);
            }
        }
    }
    let report = |what: &str, refined: &Errors, chap: &Errors| {
        for class in [Class::Square, Class::RadiusedSquare] {
            let (rm, rx, n) = refined.stats(class);
            let (cm, cx, _) = chap.stats(class);
            eprintln!(
                "{what} {class} (n {n}): refined mean {rm:.2} max {rx:.2} deg, \
                 chapter mean {cm:.2} max {cx:.2} deg"
            );
            assert!(
                cm > rm && cx > rx,
                "{what} {class}: chapter {cm} {cx} vs {rm} {rx}"
            );
            assert!(cx < 15.0, "{what} {class}: chapter max {cx}");
        }
        let (rm, rx) = refined.centroid_stats();
        let (cm, cx) = chap.centroid_stats();
        eprintln!(
            "{what} centroids: refined mean {rm:.3} max {rx:.3} mm, \
             chapter mean {cm:.3} max {cx:.3} mm"
        );
    };
    report("drawn", &refined, &chap);

    let scene = twin::scene::Scene::default();
    let (mut refined, mut chap) = (Errors::default(), Errors::default());
    for seed in 1..=6u64 {
        let (img, truth) = twin::cell::camera::render_zone(&scene, 1, seed, 1.0).unwrap();
        let cal = twin::cell::calibration::zone_calibration(&scene, 1).unwrap();
        let in_view: Vec<_> = truth.parts.iter().filter(|p| p.fully_in_view).collect();
        for (cal, errs) in [(cal.clone(), &mut refined), (chapter(cal), &mut chap)] {
            let rec = recognize(&img, &cal);
            assert_eq!(rec.pieces.len(), in_view.len(), "seed {seed}");
            for p in &rec.pieces {
                let t = util::nearest_part(&in_view, p.centroid_px);
                assert_eq!(p.class, t.class, "seed {seed} {:?}", cal.method);
                if let (Some(a), Some(b)) = (p.orientation_deg, t.orientation_deg) {
                    errs.add(t.class, t.class.orientation_error_deg(a, b).unwrap());
                    errs.add_centroid(p.centroid_mm.unwrap(), t.centroid_mm);
                }
            }
        }
    }
    report("rendered", &refined, &chap);
}
