//! The poses of the moving and placed bodies at one instant: what the renderer draws.
//!
//! Physics fills it and render reads it, so that render never depends on the physics
//! engine. Static scenery (table, conveyor, LEDs) comes from the [`Scene`](super::Scene).

use crate::shape::Shape;
use glam::{Quat, Vec3};

/// What a body is, with what the renderer needs to build its mesh.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BodyKind {
    /// A peg: a prism of `shape` along its local +z, `length_mm` long.
    Peg {
        /// Cross-section.
        shape: Shape,
        /// Length along the axis, mm.
        length_mm: f64,
    },
    /// A female block (square outside, `height_mm` tall) with a hole of `hole` shape.
    Block {
        /// Cross-section of the hole (clearance included).
        hole: Shape,
        /// Whether the mouth is chamfered.
        chamfer: bool,
    },
    /// A calibration target: a printed plate, its frame that of
    /// [`Target`](super::target::Target) (the printed face at z = 0, facing -z).
    Target {
        /// Its geometry and print.
        target: super::target::Target,
    },
}

/// One body and its pose in the world frame (mm).
///
/// A peg's frame has its origin at the area centroid of the cross-section, half-way up
/// the axis, and the shape frame's x and y axes; a block's frame has its origin at the
/// centre of its bottom face, under the centre of the hole's bounding square.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyPose {
    /// What the body is.
    pub kind: BodyKind,
    /// Position of the body frame's origin, mm.
    pub position_mm: Vec3,
    /// Orientation of the body frame.
    pub rotation: Quat,
    /// Linear velocity of the body at the instant, mm/s (what smears it in a frame).
    pub velocity_mm_s: Vec3,
}

/// The bodies to draw at one instant.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Snapshot {
    /// Simulated time of the snapshot, s (the middle of the frame's exposure).
    pub time_s: f64,
    /// The belt surface's speed along +x at the instant, mm/s (0 when it is stopped).
    pub belt_speed_mm_s: f64,
    /// The bodies.
    pub bodies: Vec<BodyPose>,
}
