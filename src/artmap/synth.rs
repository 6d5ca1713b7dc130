//! Deterministic synthetic datasets for tests, benchmarks and examples.
//!
//! They stand in for data the vision stage produces, so that the network can be checked
//! and timed on its own: each generator depends only on its arguments (ChaCha8 from an
//! explicit seed), and gives the same dataset on every machine.

use std::f64::consts::PI;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::data::Dataset;

/// Features of a CFD&POSE vector: 180 BOF values, then Xc, Yc, phi, Z, ID (chapter 6.3.9).
pub const CFD_POSE_DIM: usize = 185;

/// Number of boundary-object-function samples in a CFD&POSE vector.
pub const BOF_SAMPLES: usize = 180;

/// The class names of the three part shapes, in ID order.
pub const PART_CLASSES: [&str; 3] = ["circle", "square", "radiused_square"];

/// Column names of a CFD&POSE dataset: `d1` .. `d180`, `xc`, `yc`, `phi`, `z`, `id`.
pub fn cfd_pose_columns() -> Vec<String> {
    (1..=BOF_SAMPLES)
        .map(|i| format!("d{i}"))
        .chain(["xc", "yc", "phi", "z", "id"].map(String::from))
        .collect()
}

/// Radius of the circle of half the unit square's area.
pub fn circle_in_square_radius() -> f64 {
    (0.5 / PI).sqrt()
}

/// Carpenter et al.'s (1992) circle-in-the-square task: `n` points uniform in the unit
/// square, labelled `in` or `out` of the centred circle of half the square's area.
pub fn circle_in_square(n: usize, seed: u64) -> Dataset {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let r2 = circle_in_square_radius().powi(2);
    let mut data = Dataset::with_columns(vec!["x".into(), "y".into()])
        .unwrap_or_else(|_| unreachable!("fixed valid column names"));
    for _ in 0..n {
        let x: f32 = rng.random();
        let y: f32 = rng.random();
        let (dx, dy) = (f64::from(x) - 0.5, f64::from(y) - 0.5);
        let label = if dx * dx + dy * dy <= r2 { "in" } else { "out" };
        push_valid(&mut data, &[x, y], label);
    }
    data
}

/// A CFD&POSE-like dataset of `n` patterns of the three part classes, in turn, as the
/// chapter's first experiment had them: BOFs of parts of different sizes, divided by one
/// fixed distance rather than normalised per part.
///
/// Each BOF is the centroid-to-boundary distance of the ideal shape at 180 angles from
/// the part's measured orientation (up to +-3 degrees off), with a few percent of
/// multiplicative noise, for a part of relative size in [0.55, 1] (so a large circle and
/// a small square overlap in places, as real data did). The pose columns are uniform
/// (`xc`, `yc` in [0.1, 0.9], `phi` = orientation / 360), `z` is a part height with a
/// little noise and `id` is 0 (unknown), so the class is in the BOF alone.
pub fn cfd_pose(n: usize, seed: u64) -> Dataset {
    generate_cfd_pose(n, seed, false)
}

/// Like [`cfd_pose`], but each BOF divided by its own maximum (the chapter's "maximum
/// value divisor" normalisation of 7.1), which makes it independent of the part size.
pub fn cfd_pose_normalised(n: usize, seed: u64) -> Dataset {
    generate_cfd_pose(n, seed, true)
}

fn generate_cfd_pose(n: usize, seed: u64, normalise: bool) -> Dataset {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut data = Dataset::with_columns(cfd_pose_columns())
        .unwrap_or_else(|_| unreachable!("fixed valid column names"));
    let mut row = vec![0.0f32; CFD_POSE_DIM];
    let mut bof = [0.0f64; BOF_SAMPLES];
    // The largest distance any part can show (the sharp corner of the largest square,
    // with noise), so that raw BOFs stay within [0, 1].
    let divisor = 1.5;
    for i in 0..n {
        let class = i % PART_CLASSES.len();
        let orientation: f64 = match class {
            0 => 0.0,
            1 => rng.random_range(0.0..90.0),
            _ => rng.random_range(0.0..360.0),
        };
        let size = rng.random_range(0.4..1.0f64);
        let error = rng.random_range(-3.0..3.0f64).to_radians();
        let noise = 0.01 + 0.04 * rng.random::<f64>();
        for (k, d) in bof.iter_mut().enumerate() {
            let angle = 2.0 * PI * k as f64 / BOF_SAMPLES as f64 + error;
            let wobble = 1.0 + noise * (2.0 * rng.random::<f64>() - 1.0);
            *d = size * boundary_distance(class, angle) * wobble;
        }
        let max = if normalise {
            bof.iter().copied().fold(f64::MIN, f64::max)
        } else {
            divisor
        };
        for (dst, d) in row.iter_mut().zip(&bof) {
            *dst = (d / max).min(1.0) as f32;
        }
        row[BOF_SAMPLES] = rng.random_range(0.1..0.9);
        row[BOF_SAMPLES + 1] = rng.random_range(0.1..0.9);
        row[BOF_SAMPLES + 2] = (orientation / 360.0) as f32;
        row[BOF_SAMPLES + 3] = 0.5 + rng.random_range(-0.02..0.02f32);
        row[BOF_SAMPLES + 4] = 0.0;
        push_valid(&mut data, &row, PART_CLASSES[class]);
    }
    data
}

/// Distance from the area centroid to the boundary of a part, along the ray at `angle`
/// (radians, in the part's frame), for parts of bounding side 2.
///
/// The radiused square's rounded corner, of radius half the side, is at (+1, +1); its arc
/// is centred on the bounding square's centre, and the area centroid lies off it.
fn boundary_distance(class: usize, angle: f64) -> f64 {
    let (dx, dy) = (angle.cos(), angle.sin());
    match class {
        0 => 1.0,
        1 => 1.0 / dx.abs().max(dy.abs()),
        _ => {
            // Centroid: the square less the corner piece [0,1]^2 minus a quarter disc,
            // whose first moment is 1/6 about each axis.
            let c = -(1.0 / 6.0) / (3.0 + PI / 4.0);
            let exit_x = if dx > 0.0 {
                (1.0 - c) / dx
            } else {
                (-1.0 - c) / dx
            };
            let exit_y = if dy > 0.0 {
                (1.0 - c) / dy
            } else {
                (-1.0 - c) / dy
            };
            let t = exit_x.abs().min(exit_y.abs());
            let (px, py) = (c + t * dx, c + t * dy);
            if px > 0.0 && py > 0.0 {
                // The square's exit is in the rounded quadrant: leave through the arc
                // instead (|c + t d| = 1, the positive root).
                let b = c * (dx + dy);
                let cc = 2.0 * c * c - 1.0;
                -b + (b * b - cc).sqrt()
            } else {
                t
            }
        }
    }
}

fn push_valid(data: &mut Dataset, row: &[f32], label: &str) {
    data.push(row, label)
        .unwrap_or_else(|e| unreachable!("generated pattern is valid: {e}"));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn generators_are_deterministic_and_valid() {
        assert_eq!(cfd_pose(30, 7), cfd_pose(30, 7));
        assert_ne!(cfd_pose(30, 7), cfd_pose(30, 8));
        let d = cfd_pose(30, 7);
        assert_eq!(d.dimension(), CFD_POSE_DIM);
        assert_eq!(d.classes(), PART_CLASSES);
        assert_eq!(circle_in_square(50, 1), circle_in_square(50, 1));
    }

    #[test]
    fn circle_in_square_is_about_half_inside() {
        let d = circle_in_square(4000, 3);
        let inside = d.iter().filter(|(_, c)| *c == "in").count();
        assert!((1800..2200).contains(&inside), "{inside}");
    }

    #[test]
    fn radiused_square_profile_is_continuous_and_has_its_arc() {
        let c = -(1.0 / 6.0) / (3.0 + PI / 4.0);
        let mut last = boundary_distance(2, 0.0);
        for k in 1..=3600 {
            let d = boundary_distance(2, 2.0 * PI * f64::from(k) / 3600.0);
            assert!((d - last).abs() < 0.01, "jump at {k}");
            last = d;
        }
        // Along the diagonal into the rounded corner the boundary is on the unit arc.
        let diag = boundary_distance(2, PI / 4.0);
        assert!((diag - (1.0 - c * 2f64.sqrt())).abs() < 1e-9);
        // Towards the opposite, sharp corner it reaches the square's corner.
        let sharp = boundary_distance(2, 5.0 * PI / 4.0);
        assert!((sharp - (1.0 + c) * 2f64.sqrt()).abs() < 1e-9);
    }
}
