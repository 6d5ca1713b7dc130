//! The integration tests: one binary (wgpu and rapier are linked once), one module per area.
//! Run one area with `cargo test --test tests AREA::`.

mod util;

mod artmap;
mod calibrate;
mod cell;
mod cli;
mod dataset;
mod experiment;
mod house;
mod physics;
mod render;
mod robot;
mod scene;
mod vision;
