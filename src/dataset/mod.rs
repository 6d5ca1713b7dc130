//! CFD&POSE training sets: frames of the cell's shapes, recognised by the vision pipeline,
//! each descriptor labelled from the frame's ground truth (never from a classifier).
//!
//! Two sources of frames:
//! - [`Source::Render`]: pegs placed on the belt of a scene (zone 1), or female blocks on
//!   its table (zone 2), at random poses, sizes, positions and light, drawn by the renderer
//!   and labelled from its exact ground truth;
//! - [`Source::Drawn`]: the analytic frames of [`crate::synthetic`] (random scale, LED line
//!   turned up to 10 degrees, light gradient, noise sigma 4): the conditions of the vision
//!   tests.
//!
//! Frame `i` of a set depends only on the set's [`DatasetSpec`] and `i` (its own seed is
//! drawn from both), so frames can be made in any order on any number of threads, and an
//! interrupted set can be finished later with the same bytes ([`store`]). Each frame also
//! yields its ground-truth objects (outline polygons, poses) for the COCO file ([`coco`]).
//! The chapter trained on 2808 patterns.

pub mod coco;
mod drawn;
mod error;
mod frame;
mod generate;
mod objects;
mod place;
mod spec;
pub mod store;

pub use error::DatasetError;
pub use frame::{Frame, FrameMaker, Sample};
pub use generate::generate;
pub use objects::TrueObject;
pub use spec::{DatasetSpec, Source};

/// The distance between two points, for matching parts to what was recognised or placed.
fn distance(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}
