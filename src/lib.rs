//! `twin`: a simulation-in-the-loop digital twin of a vision-guided robotic assembly cell.
//!
//! The cell follows Lopez-Juarez et al., "Distributed Architecture for Intelligent Robotic
//! Assembly, Part III: Design of the Invariant Object Recognition System": a camera frame
//! goes through the CFD&POSE recognition pipeline ([`vision`]), whose descriptor is
//! classified by a Fuzzy ARTMAP network, and the poses guide the robot. See
//! `ARCHITECTURE.md` for the stages and how data flows between them.

#![warn(missing_docs)]

pub mod artmap;
pub mod cell;
pub mod cli;
pub mod dataset;
pub mod experiment;
pub mod frame_json;
pub mod geometry;
pub mod io;
pub mod network;
pub mod physics;
pub mod pool;
pub mod render;
pub mod robot;
pub mod scene;
pub mod shape;
pub mod synthetic;
pub mod vision;
