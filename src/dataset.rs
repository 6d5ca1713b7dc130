//! CFD&POSE training sets: random drawn frames of the cell's three shapes, recognised by
//! the vision pipeline, each descriptor labelled with the true class.
//!
//! Every frame holds one part of each class (so the classes stay balanced) at random
//! sizes (20-30 mm), rotations and positions, under random light (gain 0.4-1.4 with a
//! gradient), noise sigma 4, scale 2.9-3.5 px/mm and an LED line turned up to 10 degrees:
//! the conditions of the vision tests. The chapter trained on 2808 such patterns.

use crate::shape::{Class, Shape};
use crate::synthetic::{FrameSpec, PartSpec, draw};
use crate::vision::{Calibration, CfdPose, recognize};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// One labelled pattern.
#[derive(Clone, Debug, PartialEq)]
pub struct Sample {
    /// The descriptor the pipeline computed, as a classifier sees it (no ID, class-free
    /// orientation: see [`crate::vision::Piece::classifier_input`]).
    pub descriptor: CfdPose,
    /// The class of the part that was drawn.
    pub class: Class,
}

/// Why a training set could not be generated.
#[derive(Debug, thiserror::Error)]
pub enum DatasetError {
    /// A drawn frame did not give one piece per drawn part, each within 5 px of its
    /// part's true centroid (a pipeline failure).
    #[error(
        "frame {frame} (seed {seed}): {found} pieces recognised do not match the 3 drawn parts"
    )]
    Recognition {
        /// Index of the frame in the set.
        frame: usize,
        /// The frame's seed.
        seed: u64,
        /// How many pieces the pipeline found.
        found: usize,
    },
}

/// The spec of frame `index` of the set with seed `seed`: its own seed comes from both,
/// so any frame can be redrawn alone and threads can draw frames in any order.
pub fn frame_spec(seed: u64, index: usize) -> FrameSpec {
    let frame_seed = seed
        .wrapping_mul(0x9E37_79B9_7F4A_7C15)
        .wrapping_add(index as u64)
        .rotate_left(17);
    let mut rng = ChaCha8Rng::seed_from_u64(frame_seed);
    let mut classes = Class::ALL;
    // Fisher-Yates by hand, so the order depends only on this generator.
    for i in (1..classes.len()).rev() {
        let j = rng.random_range(0..=i);
        classes.swap(i, j);
    }
    let slots = [[35.0, 40.0], [92.0, 42.0], [62.0, 86.0]];
    let parts = classes
        .iter()
        .zip(slots)
        .map(|(&class, slot)| PartSpec {
            shape: Shape::new(class, rng.random_range(20.0..=30.0)),
            centroid_mm: [
                slot[0] + rng.random_range(-4.0..=4.0),
                slot[1] + rng.random_range(-4.0..=4.0),
            ],
            orientation_deg: rng.random_range(0.0..360.0),
        })
        .collect();
    FrameSpec {
        scale_px_per_mm: rng.random_range(2.9..=3.5),
        led_line_deg: rng.random_range(-10.0..=10.0),
        light_gain: rng.random_range(0.4..=1.4),
        gradient: [rng.random_range(-0.3..=0.3), rng.random_range(-0.3..=0.3)],
        noise_sigma: 4.0,
        parts,
        seed: frame_seed,
        ..FrameSpec::default()
    }
}

/// Generates `count` labelled patterns (rounded up to whole frames of three) from `seed`,
/// drawing and recognising frames on `threads` threads; the result does not depend on the
/// number of threads.
pub fn generate(count: usize, seed: u64, threads: usize) -> Result<Vec<Sample>, DatasetError> {
    let frames = count.div_ceil(3);
    let threads = threads.clamp(1, 64).min(frames.max(1));
    let cal = Calibration::default();
    let mut per_frame: Vec<Option<Result<Vec<Sample>, DatasetError>>> =
        (0..frames).map(|_| None).collect();
    std::thread::scope(|scope| {
        let chunk = frames.div_ceil(threads).max(1);
        for (t, slot) in per_frame.chunks_mut(chunk).enumerate() {
            let cal = &cal;
            scope.spawn(move || {
                for (k, out) in slot.iter_mut().enumerate() {
                    *out = Some(frame_samples(seed, t * chunk + k, cal));
                }
            });
        }
    });
    let mut samples = Vec::with_capacity(frames * 3);
    for r in per_frame.into_iter().flatten() {
        samples.extend(r?);
    }
    samples.truncate(count);
    Ok(samples)
}

fn frame_samples(seed: u64, index: usize, cal: &Calibration) -> Result<Vec<Sample>, DatasetError> {
    let spec = frame_spec(seed, index);
    let (img, truth) = draw(&spec);
    let rec = recognize(&img, cal);
    if rec.pieces.len() != truth.parts.len() {
        return Err(DatasetError::Recognition {
            frame: index,
            seed: spec.seed,
            found: rec.pieces.len(),
        });
    }
    // Label each piece with the drawn part nearest its centroid: scan order alone can
    // swap two parts whose top rows are within a pixel of each other.
    let mut samples = Vec::with_capacity(rec.pieces.len());
    for p in &rec.pieces {
        let t = truth
            .parts
            .iter()
            .min_by(|a, b| {
                distance(a.centroid_px, p.centroid_px)
                    .total_cmp(&distance(b.centroid_px, p.centroid_px))
            })
            .filter(|t| distance(t.centroid_px, p.centroid_px) < 5.0)
            .ok_or(DatasetError::Recognition {
                frame: index,
                seed: spec.seed,
                found: rec.pieces.len(),
            })?;
        samples.push(Sample {
            descriptor: p.classifier_input(),
            class: t.class,
        });
    }
    Ok(samples)
}

fn distance(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}
