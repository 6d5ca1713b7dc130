//! The harness that every integration test shares: drawn frames with known truth, the
//! `twin` binary, and scratch files.
#![allow(dead_code)]

pub mod camera;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use twin::shape::{Class, Shape};
use twin::synthetic::{FrameSpec, PartSpec};

/// The conditions of one frame of the vision matrix: light gain, scale, LED line angle.
#[derive(Clone, Copy, Debug)]
pub struct Conditions {
    pub gain: f64,
    pub scale_px_per_mm: f64,
    pub led_line_deg: f64,
    pub seed: u64,
}

/// A frame with three parts (one per class) at `size_mm`, rotated by `rotation_deg`
/// plus a per-class offset, under `c`: gradient, noise sigma 4 and shadows included.
pub fn three_part_frame(size_mm: f64, rotation_deg: f64, c: Conditions) -> FrameSpec {
    let jitter =
        |k: u64| ((c.seed.wrapping_mul(2654435761).wrapping_add(k * 97)) % 1000) as f64 / 1000.0;
    let positions = [[35.0, 40.0], [92.0, 42.0], [62.0, 86.0]];
    let parts = Class::ALL
        .iter()
        .zip(positions)
        .enumerate()
        .map(|(k, (&class, p))| PartSpec {
            shape: Shape::new(class, size_mm),
            centroid_mm: [
                p[0] + 4.0 * jitter(k as u64) - 2.0,
                p[1] + 4.0 * jitter(k as u64 + 7) - 2.0,
            ],
            orientation_deg: rotation_deg + 37.0 * k as f64,
        })
        .collect();
    FrameSpec {
        scale_px_per_mm: c.scale_px_per_mm,
        led_line_deg: c.led_line_deg,
        light_gain: c.gain,
        gradient: [0.3, -0.2],
        noise_sigma: 4.0,
        parts,
        seed: c.seed,
        ..FrameSpec::default()
    }
}

/// The top-level keys of the spec's JSON object, in order (`rejected` included).
pub const SPEC_KEYS: [&str; 6] = [
    "image",
    "leds_px",
    "scale_px_per_mm",
    "pieces",
    "rejected",
    "timing_us",
];

/// The `twin` binary built for these tests.
pub fn twin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_twin"))
}

/// Runs `twin` with `args` and returns its output.
pub fn run(args: &[&str]) -> Output {
    twin().args(args).output().expect("the twin binary runs")
}

/// A fresh scratch directory for one test.
pub fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

/// Pairs each recognised piece with the drawn part nearest its centroid (within 5 px);
/// scan order alone can swap parts whose top rows are within a pixel.
pub fn match_truth<'a>(
    pieces: &'a [twin::vision::Piece],
    truth: &'a twin::synthetic::FrameTruth,
) -> Vec<(&'a twin::vision::Piece, &'a twin::synthetic::TruthPart)> {
    let d = |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).hypot(a[1] - b[1]);
    pieces
        .iter()
        .map(|p| {
            let t = truth
                .parts
                .iter()
                .min_by(|a, b| {
                    d(a.centroid_px, p.centroid_px).total_cmp(&d(b.centroid_px, p.centroid_px))
                })
                .expect("a drawn part");
            assert!(
                d(t.centroid_px, p.centroid_px) < 5.0,
                "piece at {:?} matches no drawn part",
                p.centroid_px
            );
            (p, t)
        })
        .collect()
}

/// Mean grey level of the (2r+1)^2 window around pixel (x, y), clipped to the image.
pub fn window_mean(img: &image::GrayImage, x: f64, y: f64, r: i64) -> f64 {
    let (w, h) = (img.width() as i64, img.height() as i64);
    let (cx, cy) = (x.floor() as i64, y.floor() as i64);
    let (mut sum, mut n) = (0.0f64, 0.0f64);
    for j in (cy - r).max(0)..=(cy + r).min(h - 1) {
        for i in (cx - r).max(0)..=(cx + r).min(w - 1) {
            sum += img.get_pixel(i as u32, j as u32)[0] as f64;
            n += 1.0;
        }
    }
    sum / n.max(1.0)
}

/// Centroid (pixel centres at i + 0.5) and count of the pixels above `threshold` within
/// `radius` px of (x, y).
pub fn blob_centroid(
    img: &image::GrayImage,
    x: f64,
    y: f64,
    radius: f64,
    threshold: u8,
) -> ([f64; 2], usize) {
    let (mut sx, mut sy, mut n) = (0.0, 0.0, 0usize);
    let r = radius.ceil() as i64;
    for j in (y as i64 - r).max(0)..=(y as i64 + r).min(img.height() as i64 - 1) {
        for i in (x as i64 - r).max(0)..=(x as i64 + r).min(img.width() as i64 - 1) {
            let (px, py) = (i as f64 + 0.5, j as f64 + 0.5);
            if (px - x).hypot(py - y) <= radius && img.get_pixel(i as u32, j as u32)[0] > threshold
            {
                sx += px;
                sy += py;
                n += 1;
            }
        }
    }
    ([sx / n.max(1) as f64, sy / n.max(1) as f64], n)
}
