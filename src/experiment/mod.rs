//! Batch experiments: the chapter's assembly cycles (7.2), run in the simulated cell, with
//! Table 1 and its statistics against exact ground truth.

pub mod plots;
pub mod record;
pub mod report;
pub mod summary;
pub mod table;

pub use record::{CycleRecord, StageTimes, StageVisit, ZonePose};
