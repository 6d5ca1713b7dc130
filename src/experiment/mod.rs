//! Batch experiments: the chapter's assembly cycles (7.2), run in the simulated cell, with
//! Table 1 and its statistics against exact ground truth.
//!
//! | piece | module |
//! |---|---|
//! | the list of cycles (the chapter's protocol) | [`plan`] |
//! | one cycle, belt to hole | [`cycle`] |
//! | what a cycle leaves behind | [`record`] |
//! | Table 1 as CSV, JSON and text | [`table`] |
//! | the 7.2 summary beside the chapter's | [`summary`] |
//! | figures 20-22 | [`plots`] |
//! | the HTML report and the frames' overlays | [`report`] |
//! | a batch cut into shards, and the check that parts belong together | [`shard`] |
//! | the batch's folder: the files written, a part read back | [`outputs`] |
//! | each finished cycle kept as it finishes, for a batch run again to go on | [`journal`] |
//! | the statistics of a large batch | [`stats`] |
//! | limits on those statistics for CI, and their JUnit XML report | [`bounds`] |
//! | paired tests of two runs: signed-rank, Hodges-Lehmann, McNemar | [`paired`] |
//! | the batch against the chapter's Table 1: per column, two-sample Kolmogorov-Smirnov | [`validation`] |
//! | two runs of one protocol compared cycle by cycle (`twin compare`) | [`compare`] |
//! | cycles on job threads, outcomes in cycle order | [`batch`] |
//! | a scene's error budget: each source's share of the excess over the ideal cell | [`budget`] |
//! | what the camera and hand-eye calibrations buy the chapter's cell | [`calibration_study`] |
//!
//! [`run_batch`] ([`batch`]) runs a list of cycles on any number of job threads, each cycle in its
//! own world and with its own seed, and hands the outcomes over in cycle order, so that
//! the outputs do not depend on the number of jobs.

#[cfg(feature = "sim")]
pub mod batch;
#[cfg(feature = "sim")]
pub mod bounds;
#[cfg(feature = "sim")]
pub mod budget;
#[cfg(feature = "sim")]
pub mod calibration_study;
#[cfg(feature = "sim")]
pub mod compare;
#[cfg(feature = "sim")]
pub mod cycle;
#[cfg(feature = "sim")]
pub mod journal;
#[cfg(feature = "sim")]
pub mod learning;
#[cfg(feature = "sim")]
pub mod outputs;
#[cfg(feature = "sim")]
pub mod paired;
pub mod plan;
#[cfg(feature = "sim")]
pub mod plots;
#[cfg(feature = "sim")]
pub mod record;
#[cfg(feature = "sim")]
pub mod report;
#[cfg(feature = "sim")]
pub mod shard;
#[cfg(feature = "sim")]
pub mod stats;
#[cfg(feature = "sim")]
pub mod summary;
#[cfg(feature = "sim")]
pub mod table;
#[cfg(feature = "sim")]
pub mod validation;

#[cfg(feature = "sim")]
pub use batch::{BatchError, OutcomeError, run_batch};
#[cfg(feature = "sim")]
pub use cycle::{CellRunner, CycleOutcome, RecognizedFrame};
pub use plan::CycleSpec;
#[cfg(feature = "sim")]
pub use record::{CycleRecord, CycleStage, Failure, StageTimes, StageVisit, ZonePose};
