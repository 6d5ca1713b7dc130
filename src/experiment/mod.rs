//! Batch experiments: the chapter's assembly cycles (7.2), run in the simulated cell, with
//! Table 1 and its statistics against exact ground truth.

pub mod plan;
pub mod record;

pub use plan::CycleSpec;
pub use record::{CycleRecord, StageTimes, StageVisit, ZonePose};
