//! The strict drawn training set of the artmap tests and the model: samples only.

use super::{DatasetError, DatasetSpec, FrameMaker, Sample, Source};
use crate::pool::{Flow, run_ordered};
use crate::scene::Scene;

/// Generates `count` labelled patterns from drawn frames (rounded up to whole frames of
/// three) from `seed`, on `threads` threads; the result does not depend on the number of
/// threads. Strict: a frame whose pieces do not match its three parts is an error.
pub fn generate(count: usize, seed: u64, threads: usize) -> Result<Vec<Sample>, DatasetError> {
    let spec = DatasetSpec {
        patterns: count.max(1),
        seed,
        ..DatasetSpec::new(Source::Drawn)
    };
    let scene = Scene::default();
    let frames = count.div_ceil(3);
    let threads = threads.clamp(1, 64);
    let mut samples = Vec::with_capacity(frames * 3);
    run_ordered(
        frames,
        threads,
        || FrameMaker::new(&spec, &scene),
        |maker, index| {
            let f = maker.make(index)?;
            if f.samples.len() == 3 && f.unmatched_pieces == 0 {
                Ok(f.samples)
            } else {
                Err(DatasetError::Recognition {
                    frame: index,
                    seed: f.seed,
                    found: f.samples.len() + f.unmatched_pieces,
                })
            }
        },
        |_, frame_samples| {
            samples.extend(frame_samples);
            Ok(Flow::Continue)
        },
    )?;
    samples.truncate(count);
    Ok(samples)
}
