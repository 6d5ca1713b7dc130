//! Scene files: errors and fuzzing.

mod errors;
mod fuzz;
