//! What decides the bytes of a training set: its source, size, seed, zone, classes and
//! ranges, and each frame's seed and parts drawn from them.

use super::DatasetError;
use crate::shape::{Class, Shape};
use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// Where the frames of a training set come from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Source {
    /// Rendered frames of the scene (wgpu), labelled from the renderer's ground truth.
    Render,
    /// Analytic frames drawn by [`crate::synthetic`], labelled from their exact truth.
    Drawn,
}

/// Everything that decides the bytes of a training set (the scene aside).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DatasetSpec {
    /// Where the frames come from.
    pub source: Source,
    /// How many labelled patterns the set holds.
    pub patterns: usize,
    /// The seed every random choice of every frame comes from.
    pub seed: u64,
    /// The vision zone: 1, pegs (bright tops on the belt), or 2, the holes of female blocks.
    pub zone: usize,
    /// The classes in each frame, one part of each (the classes stay balanced).
    pub shapes: Vec<Class>,
    /// Sizes (diameter or side) drawn uniformly in `[min, max]`, mm.
    pub sizes_mm: [f64; 2],
    /// The light level (1 = the scene's lights, or the drawn frames' nominal gain), drawn
    /// uniformly in `[min, max]`.
    pub light_gain: [f64; 2],
    /// The orientations to cycle through, frame by frame (every part of frame `i` turned
    /// by entry `i mod len`), degrees; empty: uniform in [0, 360).
    pub orientations_deg: Vec<f64>,
}

impl DatasetSpec {
    /// The default set of a source: 2808 patterns of the three classes, 20-30 mm, light
    /// 0.5-1.4 rendered (the range the renderer's recognition tests cover) or 0.4-1.4
    /// drawn (the vision tests' range).
    pub fn new(source: Source) -> DatasetSpec {
        DatasetSpec {
            source,
            patterns: 2808,
            seed: 1,
            zone: 1,
            shapes: Class::ALL.to_vec(),
            sizes_mm: [20.0, 30.0],
            light_gain: match source {
                Source::Render => [0.5, 1.4],
                Source::Drawn => [0.4, 1.4],
            },
            orientations_deg: Vec::new(),
        }
    }

    /// Checks the values, naming the first that is wrong.
    pub fn validate(&self) -> Result<(), DatasetError> {
        let bad = |what: &str, why: String| Err(DatasetError::Spec(format!("{what}: {why}")));
        if self.patterns == 0 {
            return bad("patterns", "must be at least 1".into());
        }
        if !(1..=2).contains(&self.zone) {
            return bad("zone", format!("must be 1 or 2, not {}", self.zone));
        }
        if self.shapes.is_empty() {
            return bad("shapes", "name at least one class".into());
        }
        let mut sorted = self.shapes.clone();
        sorted.sort();
        sorted.dedup();
        if sorted.len() != self.shapes.len() {
            return bad("shapes", "a class is named twice".into());
        }
        let [lo, hi] = self.sizes_mm;
        if !(lo.is_finite() && hi.is_finite() && 12.0 <= lo && lo <= hi && hi <= 32.0) {
            return bad(
                "sizes",
                format!(
                    "{lo}..{hi} mm: expected MIN..MAX within 12..32 mm (below 12 mm a part is \
                     under the 100 mm^2 noise limit; above 32 mm it leaves the belt or its block)"
                ),
            );
        }
        let [lo, hi] = self.light_gain;
        if !(lo.is_finite() && hi.is_finite() && 0.05 <= lo && lo <= hi && hi <= 3.0) {
            return bad(
                "light",
                format!("{lo}..{hi}: expected MIN..MAX within 0.05..3"),
            );
        }
        if self.orientations_deg.iter().any(|a| !a.is_finite()) {
            return bad("orientations", "must be finite numbers".into());
        }
        Ok(())
    }

    /// The seed of frame `index`: from the set's seed and the index alone, so any frame
    /// can be made alone, in any order.
    pub fn frame_seed(&self, index: usize) -> u64 {
        self.seed
            .wrapping_mul(0x9E37_79B9_7F4A_7C15)
            .wrapping_add(index as u64)
            .rotate_left(17)
    }

    /// The parts of one frame: the classes in a shuffled order, each with its size and
    /// orientation, and the frame's light level.
    pub(super) fn draw_parts(
        &self,
        index: usize,
        rng: &mut ChaCha8Rng,
    ) -> (Vec<(Shape, f64)>, f64) {
        let mut classes = self.shapes.clone();
        // Fisher-Yates by hand, so the order depends only on this generator.
        for i in (1..classes.len()).rev() {
            let j = rng.random_range(0..=i);
            classes.swap(i, j);
        }
        let parts = classes
            .iter()
            .map(|&class| {
                let size = rng.random_range(self.sizes_mm[0]..=self.sizes_mm[1]);
                let turn = if self.orientations_deg.is_empty() {
                    rng.random_range(0.0..360.0)
                } else {
                    self.orientations_deg[index % self.orientations_deg.len()]
                };
                (Shape::new(class, size), turn)
            })
            .collect();
        let gain = rng.random_range(self.light_gain[0]..=self.light_gain[1]);
        (parts, gain)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_specs_are_refused() {
        for spec in [
            DatasetSpec {
                patterns: 0,
                ..DatasetSpec::new(Source::Drawn)
            },
            DatasetSpec {
                sizes_mm: [30.0, 20.0],
                ..DatasetSpec::new(Source::Drawn)
            },
            DatasetSpec {
                light_gain: [0.0, 1.0],
                ..DatasetSpec::new(Source::Render)
            },
            DatasetSpec {
                shapes: vec![],
                ..DatasetSpec::new(Source::Render)
            },
            DatasetSpec {
                zone: 3,
                ..DatasetSpec::new(Source::Render)
            },
        ] {
            assert!(spec.validate().is_err(), "{spec:?}");
        }
    }
}
