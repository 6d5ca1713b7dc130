//! `twin`: a simulation-in-the-loop digital twin of a vision-guided robotic assembly cell.
//!
//! The cell follows Lopez-Juarez et al., "Distributed Architecture for Intelligent Robotic
//! Assembly, Part III: Design of the Invariant Object Recognition System": a camera frame
//! goes through the CFD&POSE recognition pipeline ([`vision`]), whose descriptor is
//! classified by a Fuzzy ARTMAP network, and the poses guide the robot. See
//! `ARCHITECTURE.md` for the stages and how data flows between them.

#![warn(missing_docs)]

pub mod artmap;
#[cfg(feature = "sim")]
pub mod calibrate;
pub mod cell;
#[cfg(feature = "sim")]
pub mod cli;
#[cfg(feature = "sim")]
pub mod dataset;
pub mod experiment;
#[cfg(feature = "sim")]
pub mod frame_json;
pub mod geometry;
pub mod io;
#[cfg(feature = "sim")]
pub mod network;
#[cfg(feature = "sim")]
pub mod physics;
#[cfg(feature = "sim")]
pub mod pool;
#[cfg(feature = "sim")]
pub mod render;
#[cfg(feature = "sim")]
pub mod robot;
pub mod scene;
pub mod shape;
#[cfg(feature = "sim")]
pub mod synthetic;
pub mod vision;
