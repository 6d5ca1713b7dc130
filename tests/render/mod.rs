//! Rendering: frames, truth, the golden frames, the optics and the sensor.

mod cli;
mod determinism;
mod distortion;
mod frame;
mod golden;
mod ground_truth;
mod light_levels;
mod no_adapter;
mod recognition;
mod sensor;
mod sensor_optics;
mod shadows;
mod windows;
