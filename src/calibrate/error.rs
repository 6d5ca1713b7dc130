//! `CalibrationError`: what the target's detection and the camera's calibration fail with.

use std::path::PathBuf;

/// Why a calibration could not be made.
#[derive(Debug, thiserror::Error)]
pub enum CalibrationError {
    /// The target was not found in a frame.
    #[error("no {pattern} target of {rows} x {cols} points found in {frame}: {why}")]
    NoTarget {
        /// The frame (its file, or its number).
        frame: String,
        /// The pattern looked for.
        pattern: &'static str,
        /// Its rows of points.
        rows: u32,
        /// Its points a row.
        cols: u32,
        /// What the detector saw instead.
        why: String,
    },
    /// Too few views of the target to calibrate.
    #[error("the target is seen in {views} view(s): Zhang's method needs at least 3")]
    TooFewViews {
        /// How many views there are.
        views: usize,
    },
    /// A view holds a different number of points than the target has.
    #[error("view {view} has {found} points, the target {expected}")]
    PointCount {
        /// The view (0-based).
        view: usize,
        /// Points in the view.
        found: usize,
        /// Points of the target.
        expected: usize,
    },
    /// The views' planes do not constrain the intrinsics.
    #[error(
        "degenerate set of views: {why}; tilt the target differently in each view \
         (by 10 degrees or more, about different axes)"
    )]
    Degenerate {
        /// What made it so.
        why: String,
    },
    /// The view of the target lying flat gave no pose of the zones' plane.
    #[error("the flat view of the target gives no tilt of the camera: {why}")]
    NoTilt {
        /// What made it so.
        why: String,
    },
    /// Levenberg-Marquardt did not reach a minimum.
    #[error("the calibration did not converge after {iterations} iterations (RMS {rms_px:.3} px)")]
    NotConverged {
        /// Iterations made.
        iterations: usize,
        /// RMS reprojection error where it stopped, px.
        rms_px: f64,
    },
    /// A frame file could not be read or decoded.
    #[error("cannot read the frame {}: {why}", path.display())]
    BadFrame {
        /// The file.
        path: PathBuf,
        /// Why.
        why: String,
    },
    /// The target's geometry is impossible.
    #[error("bad target: {0}")]
    BadTarget(String),
    /// Rendering the target's views failed.
    #[error("rendering the target: {0}")]
    Render(String),
}
