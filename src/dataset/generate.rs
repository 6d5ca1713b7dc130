//! The strict drawn training set of the artmap tests and the model: samples only.

use super::{DatasetError, DatasetSpec, FrameMaker, Sample, Source};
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
    let threads = threads.clamp(1, 64).min(frames.max(1));
    let mut per_frame: Vec<Option<Result<Vec<Sample>, DatasetError>>> =
        (0..frames).map(|_| None).collect();
    std::thread::scope(|scope| {
        let chunk = frames.div_ceil(threads).max(1);
        for (t, slot) in per_frame.chunks_mut(chunk).enumerate() {
            let (spec, scene) = (&spec, &scene);
            scope.spawn(move || {
                let mut maker = match FrameMaker::new(spec, scene) {
                    Ok(m) => m,
                    Err(e) => {
                        slot[0] = Some(Err(e));
                        return;
                    }
                };
                for (k, out) in slot.iter_mut().enumerate() {
                    let index = t * chunk + k;
                    *out = Some(maker.make(index).and_then(|f| {
                        if f.samples.len() == 3 && f.unmatched_pieces == 0 {
                            Ok(f.samples)
                        } else {
                            Err(DatasetError::Recognition {
                                frame: index,
                                seed: f.seed,
                                found: f.samples.len() + f.unmatched_pieces,
                            })
                        }
                    }));
                }
            });
        }
    });
    let mut samples = Vec::with_capacity(frames * 3);
    for r in per_frame.into_iter().flatten() {
        samples.extend(r?);
    }
    samples.truncate(count);
    Ok(samples)
}
