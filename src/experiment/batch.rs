//! A batch on job threads: each cycle in its own world with its own seed, the outcomes
//! handed over in cycle order.

use super::{CellRunner, CycleOutcome, CycleRecord, CycleSpec};
use crate::cell::CameraError;
use crate::cell::eye::Eye;
use crate::pool::{Flow, run_ordered};
use crate::scene::Scene;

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

/// Runs `specs` on `jobs` threads (each with its own cell, renderer and `eye`) and calls
/// `on_outcome` with every outcome in the order of `specs`, as soon as all before it are
/// done; returns the records. Only the outcomes that wait for an earlier one are held, so
/// memory stays flat however many cycles run. An error of `on_outcome` or of a cell that
/// cannot run at all stops the batch.
pub fn run_batch(
    scene: &Scene,
    eye: &Eye,
    specs: &[CycleSpec],
    jobs: usize,
    mut on_outcome: impl FnMut(CycleOutcome) -> Result<(), OutcomeError>,
) -> Result<Vec<CycleRecord>, BatchError> {
    let mut records = Vec::with_capacity(specs.len());
    run_ordered(
        specs.len(),
        jobs,
        || Ok(CellRunner::with_eye(scene.clone(), eye.open())),
        |cell, i| cell.run(&specs[i]).map_err(BatchError::from),
        |_, outcome| {
            records.push(outcome.record.clone());
            on_outcome(outcome).map_err(BatchError::Outcome)?;
            Ok(Flow::Continue)
        },
    )?;
    Ok(records)
}
