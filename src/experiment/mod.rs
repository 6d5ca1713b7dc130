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
//! | the statistics of a large batch | [`stats`] |
//!
//! [`run_batch`] runs a list of cycles on any number of job threads, each cycle in its
//! own world and with its own seed, and hands the outcomes over in cycle order, so that
//! the outputs do not depend on the number of jobs.

pub mod cycle;
pub mod learning;
pub mod outputs;
pub mod plan;
pub mod plots;
pub mod record;
pub mod report;
pub mod shard;
pub mod stats;
pub mod summary;
pub mod table;

pub use cycle::{CellRunner, CycleOutcome, RecognizedFrame};
pub use plan::CycleSpec;
pub use record::{CycleRecord, CycleStage, Failure, StageTimes, StageVisit, ZonePose};

use crate::cell::CameraError;
use crate::scene::Scene;
use crate::vision::Classifier;

/// What the caller of [`run_batch`] may fail with while it takes an outcome (writing a
/// frame, say): any error, kept whole for the caller to report.
pub type OutcomeError = Box<dyn std::error::Error + Send + Sync>;

/// Why a batch stopped before its last cycle.
#[derive(Debug, thiserror::Error)]
pub enum BatchError {
    /// A cell could not run at all (no graphics adapter, a camera it cannot set up).
    #[error(transparent)]
    Cell(#[from] CameraError),
    /// Taking an outcome failed.
    #[error(transparent)]
    Outcome(OutcomeError),
}
use std::collections::BTreeMap;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc;

/// Runs `specs` on `jobs` threads (each with its own cell and renderer) and calls
/// `on_outcome` with every outcome in the order of `specs`, as soon as all before it are
/// done; returns the records. Only the outcomes that wait for an earlier one are held, so
/// memory stays flat however many cycles run. An error of `on_outcome` or of a cell that
/// cannot run at all stops the batch.
pub fn run_batch(
    scene: &Scene,
    classifier: Arc<dyn Classifier + Send + Sync>,
    specs: &[CycleSpec],
    jobs: usize,
    mut on_outcome: impl FnMut(CycleOutcome) -> Result<(), OutcomeError>,
) -> Result<Vec<CycleRecord>, BatchError> {
    let jobs = jobs.clamp(1, specs.len().max(1));
    let next = AtomicUsize::new(0);
    let stop = AtomicBool::new(false);
    let mut records = Vec::with_capacity(specs.len());
    std::thread::scope(|s| -> Result<(), BatchError> {
        let (tx, rx) = mpsc::sync_channel::<(usize, Result<CycleOutcome, CameraError>)>(jobs);
        for _ in 0..jobs {
            let tx = tx.clone();
            let (next, stop, classifier) = (&next, &stop, classifier.clone());
            s.spawn(move || {
                let mut cell = CellRunner::new(scene.clone(), classifier);
                loop {
                    let i = next.fetch_add(1, Ordering::SeqCst);
                    if i >= specs.len() || stop.load(Ordering::SeqCst) {
                        break;
                    }
                    if tx.send((i, cell.run(&specs[i]))).is_err() {
                        break;
                    }
                }
            });
        }
        drop(tx);
        let mut waiting = BTreeMap::new();
        let mut due = 0;
        for (i, outcome) in rx {
            waiting.insert(i, outcome);
            while let Some(outcome) = waiting.remove(&due) {
                due += 1;
                let handled = outcome.map_err(BatchError::from).and_then(|o| {
                    records.push(o.record.clone());
                    on_outcome(o).map_err(BatchError::Outcome)
                });
                if let Err(e) = handled {
                    stop.store(true, Ordering::SeqCst);
                    return Err(e);
                }
            }
        }
        Ok(())
    })?;
    Ok(records)
}
