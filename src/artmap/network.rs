//! The Fuzzy ARTMAP network: category choice, vigilance, match tracking and learning.
//!
//! The supervised form used here is the usual one for classification: ART_a clusters the
//! complement-coded inputs, and the map field sends each ART_a category to one class
//! label. With class labels as ART_b inputs and fast learning, ART_b and the map field of
//! Carpenter et al. (1992) reduce exactly to this category-to-label table.

use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;

use super::data::{Dataset, validate_features, validate_label};
use super::error::{ArtmapError, PatternError};
use super::kernel::{self, padded_len};
use super::params::Params;

/// A class prediction for one input, made without learning.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Prediction {
    /// Index of the predicted class in [`FuzzyArtmap::labels`].
    pub label: usize,
    /// Index of the winning category (the max-T_j one, lowest index on ties).
    pub category: usize,
    /// The winner's choice value T_J = |I ^ w_J| / (alpha + |w_J|).
    pub activation: f32,
    /// The winner's match |I ^ w_J| / |I| in [0, 1]: 1 when the input lies inside the
    /// category's box; usable as a confidence.
    pub match_ratio: f32,
}

/// What one supervised presentation did to the network.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TrainOutcome {
    /// Index of the taught class in [`FuzzyArtmap::labels`].
    pub label: usize,
    /// The category that learnt the input (a new one when `committed`).
    pub category: usize,
    /// Whether a new category was committed for the input.
    pub committed: bool,
    /// Whether any weight changed (always true when `committed`).
    pub changed: bool,
    /// Whether the class label was new to the network.
    pub new_label: bool,
    /// The class [`FuzzyArtmap::predict`] gave before learning, if there was a category.
    pub predicted_before: Option<usize>,
    /// Categories rejected during the search (by vigilance or by match tracking).
    pub resets: usize,
}

impl TrainOutcome {
    /// Whether the prediction before learning was right.
    pub fn correct_before(&self) -> bool {
        self.predicted_before == Some(self.label)
    }
}

/// Summary of one pass over a dataset.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EpochStats {
    /// Patterns presented.
    pub patterns: usize,
    /// Patterns whose prediction before their own update was right.
    pub correct_before_learning: usize,
    /// `correct_before_learning / patterns` (0 for an empty epoch): the on-line accuracy.
    pub accuracy_before_learning: f64,
    /// Categories after the epoch.
    pub categories: usize,
    /// Categories committed during the epoch.
    pub committed: usize,
    /// Presentations that changed a weight (commitments included).
    pub changed: usize,
}

impl EpochStats {
    /// Whether the epoch left the network untouched, so that any further epoch over the
    /// same patterns (in any order) changes nothing either.
    pub fn converged(&self) -> bool {
        self.changed == 0
    }
}

/// How [`FuzzyArtmap::train`] runs its epochs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TrainConfig {
    /// Upper bound on the epochs; default 100.
    pub max_epochs: usize,
    /// `Some(seed)`: each epoch presents a fresh ChaCha8 shuffle drawn from one generator
    /// seeded with it; `None` (default): dataset order every epoch.
    pub order_seed: Option<u64>,
    /// Stop after the first epoch that changes nothing; default true.
    pub stop_when_converged: bool,
}

impl Default for TrainConfig {
    fn default() -> Self {
        TrainConfig {
            max_epochs: 100,
            order_seed: None,
            stop_when_converged: true,
        }
    }
}

/// Accuracy of a network on a labelled dataset (no learning).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Evaluation {
    /// Patterns classified.
    pub patterns: usize,
    /// Patterns predicted as their own class.
    pub correct: usize,
    /// `correct / patterns` (0 for an empty dataset).
    pub accuracy: f64,
    /// Patterns whose class the network has never been taught (always counted wrong).
    pub unknown_class: usize,
}

/// How a network names a labelled dataset: the confusion matrix and its accuracy.
#[derive(Clone, Debug, PartialEq)]
pub struct Confusion {
    /// The rows: the dataset's classes, the true class of each pattern.
    pub true_classes: Vec<String>,
    /// The columns: the network's classes; `counts` has one more column for patterns
    /// that no category could place.
    pub predicted_classes: Vec<String>,
    /// `counts[row][column]`: how many patterns of a true class got a predicted one.
    pub counts: Vec<Vec<usize>>,
    /// The accuracy the matrix gives.
    pub evaluation: Evaluation,
}

/// A presentation order over `len` patterns, shuffled by ChaCha8 from `seed`.
pub fn shuffled_order(len: usize, seed: u64) -> Vec<usize> {
    let mut order: Vec<usize> = (0..len).collect();
    order.shuffle(&mut ChaCha8Rng::seed_from_u64(seed));
    order
}

/// A Fuzzy ARTMAP classifier that learns on-line, one labelled pattern at a time.
///
/// Inputs are vectors a in [0, 1]^M; the network complement-codes them as
/// I = (a, 1 - a), so |I| = M and each category is a box in the input space.
#[derive(Clone, Debug)]
pub struct FuzzyArtmap {
    params: Params,
    dim: usize,
    /// Half-block length: M rounded up to the kernel's lane count (zero padding).
    padded: usize,
    /// All categories, one block of `2 * padded` each: `u` then `v` (see `kernel`).
    weights: Vec<f32>,
    /// |w_j|, kept in step with `weights` so the choice needs no second pass.
    norms: Vec<f32>,
    /// Map field: the class index of each category.
    category_labels: Vec<usize>,
    labels: Vec<String>,
    /// Per-pattern workspace (|I ^ w_j|, then T_j with resets marked), reused so that
    /// learning allocates only when a category is committed.
    scratch_match: Vec<f32>,
    scratch_choice: Vec<f32>,
}

impl PartialEq for FuzzyArtmap {
    fn eq(&self, other: &Self) -> bool {
        self.params == other.params
            && self.dim == other.dim
            && self.weights == other.weights
            && self.category_labels == other.category_labels
            && self.labels == other.labels
    }
}

/// A choice value below every real one: marks a reset category during a search.
const RESET: f32 = -1.0;

impl FuzzyArtmap {
    /// An untrained network for inputs of `dim` features.
    pub fn new(dim: usize, params: Params) -> Result<Self, ArtmapError> {
        params.validate()?;
        if dim == 0 {
            return Err(ArtmapError::ZeroDimension);
        }
        Ok(FuzzyArtmap {
            params,
            dim,
            padded: padded_len(dim),
            weights: Vec::new(),
            norms: Vec::new(),
            category_labels: Vec::new(),
            labels: Vec::new(),
            scratch_match: Vec::new(),
            scratch_choice: Vec::new(),
        })
    }

    /// Rebuilds a network from stored parts, checking only what the model layer cannot:
    /// `weights` are per category `(u, v)` of `2 * dim` values.
    pub(crate) fn from_parts(
        params: Params,
        dim: usize,
        labels: Vec<String>,
        categories: impl IntoIterator<Item = (usize, Vec<f32>)>,
    ) -> Result<Self, ArtmapError> {
        let mut net = FuzzyArtmap::new(dim, params)?;
        net.labels = labels;
        for (label, w) in categories {
            debug_assert_eq!(w.len(), 2 * dim);
            net.push_category(&w[..dim], &w[dim..], label);
        }
        Ok(net)
    }

    /// The learning parameters.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// The input dimension M (features per pattern, before complement coding).
    pub fn dimension(&self) -> usize {
        self.dim
    }

    /// Number of committed categories.
    pub fn categories(&self) -> usize {
        self.category_labels.len()
    }

    /// The class names, indexed by label index.
    pub fn labels(&self) -> &[String] {
        &self.labels
    }

    /// The label index of a class name, if the network knows it.
    pub fn label_index(&self, name: &str) -> Option<usize> {
        self.labels.iter().position(|l| l == name)
    }

    /// The class name of a label index.
    pub fn label_name(&self, label: usize) -> Option<&str> {
        self.labels.get(label).map(String::as_str)
    }

    /// The class index the map field gives category `j`.
    pub fn category_label(&self, j: usize) -> Option<usize> {
        self.category_labels.get(j).copied()
    }

    /// Category `j`'s weight halves `(u, v)`, M values each: w_j = (u, v) faces I = (a, 1 - a).
    pub fn category_weights(&self, j: usize) -> Option<(&[f32], &[f32])> {
        if j >= self.categories() {
            return None;
        }
        let block = &self.weights[j * 2 * self.padded..(j + 1) * 2 * self.padded];
        let (u, v) = block.split_at(self.padded);
        Some((&u[..self.dim], &v[..self.dim]))
    }

    /// Checks that data of `dim` features per pattern fits this network.
    pub fn check_dimension(&self, dim: usize) -> Result<(), ArtmapError> {
        if dim == self.dim {
            Ok(())
        } else {
            Err(ArtmapError::DimensionMismatch {
                network: self.dim,
                data: dim,
            })
        }
    }

    /// Predicts the class of `input` without learning; `None` when the network has no
    /// category yet or the input is invalid ([`Self::classify`] says why).
    pub fn predict(&self, input: &[f32]) -> Option<Prediction> {
        validate_features(input, self.dim).ok()?;
        self.predict_valid(input)
    }

    /// Like [`Self::predict`], but an invalid input is an error naming the feature.
    pub fn classify(&self, input: &[f32]) -> Result<Option<Prediction>, PatternError> {
        validate_features(input, self.dim)?;
        Ok(self.predict_valid(input))
    }

    fn predict_valid(&self, input: &[f32]) -> Option<Prediction> {
        let (category, activation, m) = kernel::best(
            input,
            &self.weights,
            self.padded,
            &self.norms,
            self.params.alpha,
        )?;
        Some(Prediction {
            label: self.category_labels[category],
            category,
            activation,
            match_ratio: m / self.dim as f32,
        })
    }

    /// Classifies every pattern of `data` and counts the right ones (no learning).
    pub fn evaluate(&self, data: &Dataset) -> Result<Evaluation, ArtmapError> {
        Ok(self.confusion(data)?.evaluation)
    }

    /// Classifies every pattern of a labelled dataset (no learning) and counts each true
    /// class against each predicted one.
    pub fn confusion(&self, data: &Dataset) -> Result<Confusion, ArtmapError> {
        self.check_dimension(data.dimension())?;
        let map = self.class_map(data);
        let none = self.labels.len();
        let mut counts = vec![vec![0usize; none + 1]; data.classes().len()];
        let mut correct = 0;
        let mut unknown_class = 0;
        for i in 0..data.len() {
            let predicted = self.predict_valid(data.row(i)).map(|p| p.label);
            counts[data.target(i)][predicted.unwrap_or(none)] += 1;
            match map[data.target(i)] {
                Some(want) => {
                    if predicted == Some(want) {
                        correct += 1;
                    }
                }
                None => unknown_class += 1,
            }
        }
        Ok(Confusion {
            true_classes: data.classes().to_vec(),
            predicted_classes: self.labels.clone(),
            counts,
            evaluation: Evaluation {
                patterns: data.len(),
                correct,
                accuracy: ratio(correct, data.len()),
                unknown_class,
            },
        })
    }

    /// Teaches one labelled pattern (on-line learning); a label never seen before
    /// becomes a new class.
    ///
    /// The search follows Carpenter et al. (1992): categories are tried in order of
    /// decreasing T_j; one that fails the vigilance |I ^ w_J| / |I| >= rho is reset; one
    /// that passes but maps to another class raises rho to |I ^ w_J| / |I| + epsilon
    /// (match tracking) and is reset. The first one that passes with the right class
    /// learns w_J <- beta (I ^ w_J) + (1 - beta) w_J. The uncommitted node (w = 1, so
    /// T = M / (alpha + 2M)) takes part in the choice like the others: when it wins, or
    /// every category is reset, a new category is committed with w = I exactly (fast
    /// commit). A new category is committed even when match tracking has pushed rho
    /// above 1 (an input identical to a category of another class), so that every
    /// presented pattern is learnt.
    pub fn train_one(&mut self, input: &[f32], label: &str) -> Result<TrainOutcome, ArtmapError> {
        validate_features(input, self.dim)?;
        validate_label(label)?;
        let target = self.label_index(label);
        let outcome = self.learn(input, target, None)?;
        if target.is_none() {
            self.labels.push(label.to_owned());
        }
        Ok(outcome)
    }

    /// Seeds a network with canonical "clue" patterns, `(features, class)` pairs.
    ///
    /// This is plain [`Self::train_one`] on each clue, in order: on a fresh network with
    /// fast learning each distinct clue of a new class commits one category that is the
    /// clue itself, so later training starts from the canonical prototypes. Returns the
    /// outcome of each clue; an error names the clue's index as the pattern.
    pub fn seed_with<'a, I>(&mut self, clues: I) -> Result<Vec<TrainOutcome>, ArtmapError>
    where
        I: IntoIterator<Item = (&'a [f32], &'a str)>,
    {
        let mut outcomes = Vec::new();
        for (row, (features, label)) in clues.into_iter().enumerate() {
            let outcome = self
                .train_one(features, label)
                .map_err(|e| at_row(e, row))?;
            outcomes.push(outcome);
        }
        Ok(outcomes)
    }

    /// One pass over `data` in the given order of pattern indices, learning each.
    ///
    /// The order may repeat or omit patterns. Classes of `data` that the network does not
    /// know yet become new classes when first presented.
    pub fn train_epoch(
        &mut self,
        data: &Dataset,
        order: &[usize],
    ) -> Result<EpochStats, ArtmapError> {
        self.check_dimension(data.dimension())?;
        if let Some((position, &index)) = order.iter().enumerate().find(|(_, i)| **i >= data.len())
        {
            return Err(ArtmapError::OrderOutOfRange {
                position,
                index,
                len: data.len(),
            });
        }
        // The dataset's class indices, resolved once so that no string is touched per
        // pattern; a class is registered with the network on its first success.
        let mut map = self.class_map(data);
        let mut stats = EpochStats {
            patterns: order.len(),
            correct_before_learning: 0,
            accuracy_before_learning: 0.0,
            categories: 0,
            committed: 0,
            changed: 0,
        };
        for &i in order {
            let class = data.target(i);
            let outcome = self.learn(data.row(i), map[class], Some(i))?;
            if map[class].is_none() {
                self.labels.push(data.classes()[class].clone());
                map[class] = Some(outcome.label);
            }
            stats.correct_before_learning += usize::from(outcome.correct_before());
            stats.committed += usize::from(outcome.committed);
            stats.changed += usize::from(outcome.changed);
        }
        stats.accuracy_before_learning = ratio(stats.correct_before_learning, stats.patterns);
        stats.categories = self.categories();
        Ok(stats)
    }

    /// One epoch in a ChaCha8 shuffle of the dataset drawn from `seed`.
    pub fn train_epoch_shuffled(
        &mut self,
        data: &Dataset,
        seed: u64,
    ) -> Result<EpochStats, ArtmapError> {
        let order = shuffled_order(data.len(), seed);
        self.train_epoch(data, &order)
    }

    /// Trains for several epochs as `config` says, returning each epoch's statistics.
    pub fn train(
        &mut self,
        data: &Dataset,
        config: &TrainConfig,
    ) -> Result<Vec<EpochStats>, ArtmapError> {
        let mut order: Vec<usize> = (0..data.len()).collect();
        let mut rng = config.order_seed.map(ChaCha8Rng::seed_from_u64);
        let mut history = Vec::new();
        for _ in 0..config.max_epochs {
            if let Some(rng) = rng.as_mut() {
                order.shuffle(rng);
            }
            let stats = self.train_epoch(data, &order)?;
            history.push(stats);
            if config.stop_when_converged && stats.converged() {
                break;
            }
        }
        Ok(history)
    }

    /// Network label index of each dataset class, `None` for classes not known yet.
    fn class_map(&self, data: &Dataset) -> Vec<Option<usize>> {
        data.classes().iter().map(|c| self.label_index(c)).collect()
    }

    /// The search and learning of one valid pattern; `target` is the network's label
    /// index, or `None` for a class that will get index `labels.len()`. `row` only
    /// labels a capacity error.
    fn learn(
        &mut self,
        a: &[f32],
        target: Option<usize>,
        row: Option<usize>,
    ) -> Result<TrainOutcome, ArtmapError> {
        let n = self.categories();
        let m_dim = self.dim as f32;
        let alpha = self.params.alpha;
        let label = target.unwrap_or(self.labels.len());

        self.scratch_match.resize(n, 0.0);
        self.scratch_choice.resize(n, 0.0);
        kernel::match_all(a, &self.weights, self.padded, &mut self.scratch_match);
        for ((t, &m), &w) in self
            .scratch_choice
            .iter_mut()
            .zip(&self.scratch_match)
            .zip(&self.norms)
        {
            *t = m / (alpha + w);
        }
        let predicted_before = argmax(&self.scratch_choice).map(|j| self.category_labels[j]);

        let mut resets = 0;
        let mut resonant = None;
        if target.is_some() {
            let uncommitted = m_dim / (alpha + 2.0 * m_dim);
            let mut rho = self.params.rho_bar;
            while let Some(j) = argmax(&self.scratch_choice) {
                // Ties with the uncommitted node go to the committed category, which has
                // the lower index in the 1992 paper's node order.
                if self.scratch_choice[j] < uncommitted {
                    break;
                }
                let ratio = self.scratch_match[j] / m_dim;
                if ratio >= rho && self.category_labels[j] == label {
                    resonant = Some(j);
                    break;
                }
                if ratio >= rho {
                    rho = ratio + self.params.epsilon;
                }
                self.scratch_choice[j] = RESET;
                resets += 1;
            }
        }

        let (category, committed, changed) = match resonant {
            Some(j) => (j, false, self.recode(j, a)),
            None => {
                if let Some(max) = self.params.max_categories
                    && n >= max
                {
                    return Err(ArtmapError::CapacityExceeded { row, max });
                }
                self.push_category_iter(a, a.iter().map(|x| 1.0 - x), label);
                (n, true, true)
            }
        };
        Ok(TrainOutcome {
            label,
            category,
            committed,
            changed,
            new_label: target.is_none(),
            predicted_before,
            resets,
        })
    }

    /// w_J <- beta (I ^ w_J) + (1 - beta) w_J; returns whether a weight changed.
    fn recode(&mut self, j: usize, a: &[f32]) -> bool {
        let beta = self.params.beta;
        let p = self.padded;
        let block = &mut self.weights[j * 2 * p..(j + 1) * 2 * p];
        let (u, v) = block.split_at_mut(p);
        let mut changed = false;
        for ((&x, u), v) in a.iter().zip(u.iter_mut()).zip(v.iter_mut()) {
            let nu = learn_value(beta, x, *u);
            let nv = learn_value(beta, 1.0 - x, *v);
            changed |= nu != *u || nv != *v;
            *u = nu;
            *v = nv;
        }
        if changed {
            self.norms[j] = kernel::norm(u, v);
        }
        changed
    }

    fn push_category(&mut self, u: &[f32], v: &[f32], label: usize) {
        self.push_category_iter(u, v.iter().copied(), label);
    }

    /// Appends a zero-padded block and its norm; the only allocation on the learning path.
    fn push_category_iter(&mut self, u: &[f32], v: impl Iterator<Item = f32>, label: usize) {
        let p = self.padded;
        let start = self.weights.len();
        self.weights.resize(start + 2 * p, 0.0);
        let block = &mut self.weights[start..];
        block[..u.len()].copy_from_slice(u);
        for (dst, x) in block[p..].iter_mut().zip(v) {
            *dst = x;
        }
        let (bu, bv) = block.split_at(p);
        self.norms.push(kernel::norm(bu, bv));
        self.category_labels.push(label);
    }
}

/// One weight's update; beta = 1 is kept exact (and cheap) as the plain minimum.
#[inline(always)]
fn learn_value(beta: f32, input: f32, w: f32) -> f32 {
    let m = if input < w { input } else { w };
    if beta == 1.0 {
        m
    } else {
        beta * m + (1.0 - beta) * w
    }
}

/// Index of the largest value, lowest on ties; reset entries (negative) never win.
#[inline]
fn argmax(values: &[f32]) -> Option<usize> {
    let mut best: Option<(usize, f32)> = None;
    for (j, &t) in values.iter().enumerate() {
        if t >= 0.0 && best.is_none_or(|(_, bt)| t > bt) {
            best = Some((j, t));
        }
    }
    best.map(|(j, _)| j)
}

fn ratio(part: usize, whole: usize) -> f64 {
    if whole == 0 {
        0.0
    } else {
        part as f64 / whole as f64
    }
}

/// Attributes an input error to pattern `row` (other errors pass through).
fn at_row(e: ArtmapError, row: usize) -> ArtmapError {
    match e {
        ArtmapError::Input(i) => ArtmapError::Input(i.at_row(row)),
        ArtmapError::CapacityExceeded { max, .. } => ArtmapError::CapacityExceeded {
            row: Some(row),
            max,
        },
        other => other,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn net(dim: usize) -> FuzzyArtmap {
        FuzzyArtmap::new(dim, Params::default()).unwrap()
    }

    fn bits(n: &FuzzyArtmap) -> Vec<u32> {
        (0..n.categories())
            .flat_map(|j| {
                let (u, v) = n.category_weights(j).unwrap();
                u.iter().chain(v).map(|x| x.to_bits()).collect::<Vec<_>>()
            })
            .collect()
    }

    #[test]
    fn confusion_counts_each_true_class_against_each_prediction() {
        let mut n = net(2);
        n.train_one(&[0.1, 0.1], "a").unwrap();
        n.train_one(&[0.9, 0.9], "b").unwrap();
        let mut data = Dataset::new(2).unwrap();
        data.push(&[0.12, 0.1], "a").unwrap();
        data.push(&[0.1, 0.14], "a").unwrap();
        data.push(&[0.15, 0.1], "b").unwrap();
        data.push(&[0.88, 0.9], "b").unwrap();
        data.push(&[0.9, 0.85], "c").unwrap();
        let c = n.confusion(&data).unwrap();
        assert_eq!(c.true_classes, ["a", "b", "c"]);
        assert_eq!(c.predicted_classes, ["a", "b"]);
        // Columns: a, b, and the patterns no category placed (none on a trained net).
        assert_eq!(c.counts, [[2, 0, 0], [1, 1, 0], [0, 1, 0]]);
        assert_eq!((c.evaluation.correct, c.evaluation.unknown_class), (3, 1));
        assert_eq!(c.evaluation, n.evaluate(&data).unwrap());
        let untrained = net(2).confusion(&data).unwrap();
        assert_eq!(untrained.counts, [[2], [2], [1]]);
    }

    #[test]
    fn first_pattern_commits_its_complement_code() {
        let mut n = net(3);
        assert_eq!(n.predict(&[0.2, 0.4, 0.6]), None);
        let o = n.train_one(&[0.2, 0.4, 0.6], "a").unwrap();
        assert!(o.committed && o.changed && o.new_label);
        assert_eq!((o.label, o.category, o.predicted_before), (0, 0, None));
        let (u, v) = n.category_weights(0).unwrap();
        assert_eq!(u, [0.2, 0.4, 0.6]);
        assert_eq!(v, [0.8, 0.6, 1.0 - 0.6]);
        let p = n.predict(&[0.2, 0.4, 0.6]).unwrap();
        assert_eq!((p.label, p.category), (0, 0));
        assert!((p.match_ratio - 1.0).abs() < 1e-6);
    }

    #[test]
    fn fast_learning_expands_the_box_to_cover_both_inputs() {
        let mut n = net(2);
        n.train_one(&[0.2, 0.3], "a").unwrap();
        let o = n.train_one(&[0.4, 0.1], "a").unwrap();
        assert!(!o.committed && o.changed && o.correct_before());
        let (u, v) = n.category_weights(0).unwrap();
        // u = min of the inputs, v = min of the complements = 1 - max of the inputs.
        assert_eq!(u, [0.2, 0.1]);
        assert_eq!(v, [1.0 - 0.4, 1.0 - 0.3]);
        // An input inside the box changes nothing.
        let o = n.train_one(&[0.3, 0.2], "a").unwrap();
        assert!(!o.changed);
    }

    #[test]
    fn a_far_input_of_a_new_class_commits_a_new_category() {
        let mut n = net(1);
        n.train_one(&[0.1], "low").unwrap();
        n.train_one(&[0.3], "low").unwrap();
        // 0.9 is predicted `low` (the only category), but the uncommitted node's choice
        // value beats the `low` box's, so a new category is committed for `high`.
        let o = n.train_one(&[0.9], "high").unwrap();
        assert!(o.committed && o.new_label);
        assert_eq!(o.predicted_before, Some(0));
        let o = n.train_one(&[0.7], "high").unwrap();
        assert_eq!(o.predicted_before, Some(1));
        assert!(o.correct_before() && !o.committed);
        // 0.2 lies inside the `low` box; it goes on being `low`.
        assert_eq!(n.predict(&[0.2]).unwrap().label, 0);
        assert_eq!(n.categories(), 2);
        assert_eq!(n.labels(), ["low", "high"]);
    }

    #[test]
    fn match_tracking_resets_wrong_category_and_finds_the_right_one() {
        let mut n = net(2);
        // A large `b` box K = [0.2, 0.8]^2, then an `a` point J = (0.5, 0.85) above it.
        for p in [[0.2, 0.2], [0.5, 0.5], [0.8, 0.8]] {
            n.train_one(&p, "b").unwrap();
        }
        assert_eq!(n.categories(), 1);
        n.train_one(&[0.5, 0.85], "a").unwrap();
        assert_eq!(n.categories(), 2);
        // (0.5, 0.8) lies on K's edge, so K wins the choice (T = 0.999 against 0.974)
        // and passes rho_bar = 0, but predicts `b`: match tracking raises rho to
        // 0.4 + epsilon, which J (match 0.975) passes; J learns, nothing is committed.
        let o = n.train_one(&[0.5, 0.8], "a").unwrap();
        assert_eq!(o.predicted_before, n.label_index("b"));
        assert_eq!(
            (o.category, o.resets, o.committed, o.changed),
            (1, 1, false, true)
        );
        assert_eq!(n.predict(&[0.5, 0.8]).unwrap().category, 1);
        let (u, v) = n.category_weights(1).unwrap();
        assert_eq!(u, [0.5, 0.8]);
        assert_eq!(v, [0.5, 1.0 - 0.85]);
    }

    #[test]
    fn higher_vigilance_makes_more_categories() {
        let points: Vec<[f32; 2]> = (0..40)
            .map(|i| [(i as f32 * 0.618).fract(), (i as f32 * 0.377).fract()])
            .collect();
        let count = |rho: f32| {
            let mut n = FuzzyArtmap::new(2, Params::with_vigilance(rho)).unwrap();
            for p in &points {
                n.train_one(p, "one").unwrap();
            }
            n.categories()
        };
        assert_eq!(count(0.0), 1);
        assert!(count(0.9) > count(0.5));
    }

    #[test]
    fn slow_recode_moves_weights_part_way() {
        let p = Params {
            beta: 0.5,
            ..Params::default()
        };
        let mut n = FuzzyArtmap::new(1, p).unwrap();
        n.train_one(&[0.6], "a").unwrap();
        n.train_one(&[0.2], "a").unwrap();
        let (u, v) = n.category_weights(0).unwrap();
        // Fast commit took 0.6 exactly; the recode goes half way to min(0.2, 0.6).
        assert!((u[0] - 0.4).abs() < 1e-6, "{u:?}");
        assert!((v[0] - 0.4).abs() < 1e-6, "{v:?}");
    }

    #[test]
    fn identical_input_with_another_label_still_gets_learnt() {
        for epsilon in [0.001, -0.001] {
            let mut n = FuzzyArtmap::new(
                2,
                Params {
                    epsilon,
                    ..Params::default()
                },
            )
            .unwrap();
            n.train_one(&[0.5, 0.5], "a").unwrap();
            let o = n.train_one(&[0.5, 0.5], "b").unwrap();
            assert!(o.committed);
            assert_eq!(n.categories(), 2);
        }
    }

    #[test]
    fn invalid_inputs_are_named_errors_and_change_nothing() {
        let mut n = net(3);
        n.train_one(&[0.0, 0.0, 0.0], "a").unwrap();
        let before = n.clone();
        let e = n.train_one(&[0.0, 1.5, 0.0], "a").unwrap_err();
        assert_eq!(
            e,
            ArtmapError::Input(PatternError::OutOfRange {
                row: None,
                column: 1,
                value: 1.5
            })
        );
        assert!(e.to_string().contains("feature 1"));
        assert!(n.train_one(&[0.0, 0.0], "a").is_err());
        assert!(n.train_one(&[f32::NAN, 0.0, 0.0], "a").is_err());
        assert!(n.train_one(&[0.0, 0.0, 0.0], "").is_err());
        assert_eq!(n, before);
        assert_eq!(n.labels(), ["a"]);
        assert_eq!(n.predict(&[0.0, 2.0, 0.0]), None);
        assert_eq!(
            n.classify(&[0.0, 0.0, -1.0]).unwrap_err(),
            PatternError::OutOfRange {
                row: None,
                column: 2,
                value: -1.0
            }
        );
        assert!(n.classify(&[0.0; 3]).unwrap().is_some());
    }

    #[test]
    fn capacity_limit_is_an_error_and_the_label_is_not_registered() {
        let p = Params {
            max_categories: Some(1),
            ..Params::default()
        };
        let mut n = FuzzyArtmap::new(1, p).unwrap();
        n.train_one(&[0.1], "a").unwrap();
        let e = n.train_one(&[0.9], "b").unwrap_err();
        assert_eq!(e, ArtmapError::CapacityExceeded { row: None, max: 1 });
        assert_eq!(n.labels(), ["a"]);
        assert_eq!(n.categories(), 1);
    }

    #[test]
    fn epoch_checks_dimension_and_order() {
        let mut d = Dataset::new(2).unwrap();
        d.push(&[0.1, 0.2], "a").unwrap();
        let mut n = net(3);
        assert_eq!(
            n.train_epoch(&d, &[0]).unwrap_err(),
            ArtmapError::DimensionMismatch {
                network: 3,
                data: 2
            }
        );
        let mut n = net(2);
        assert_eq!(
            n.train_epoch(&d, &[0, 1]).unwrap_err(),
            ArtmapError::OrderOutOfRange {
                position: 1,
                index: 1,
                len: 1
            }
        );
        assert_eq!(n.categories(), 0);
    }

    #[test]
    fn epochs_learn_new_dataset_classes_and_report_online_accuracy() {
        let mut d = Dataset::new(1).unwrap();
        for (x, c) in [(0.1, "a"), (0.9, "b"), (0.15, "a"), (0.85, "b")] {
            d.push(&[x], c).unwrap();
        }
        let mut n = net(1);
        let s = n.train_epoch(&d, &[0, 1, 2, 3]).unwrap();
        assert_eq!(s.patterns, 4);
        assert_eq!(s.correct_before_learning, 2);
        assert_eq!(s.categories, 2);
        assert_eq!(n.labels(), ["a", "b"]);
        let s = n.train_epoch(&d, &[3, 2, 1, 0]).unwrap();
        assert_eq!(s.accuracy_before_learning, 1.0);
        assert!(s.converged());
        let e = n.evaluate(&d).unwrap();
        assert_eq!((e.correct, e.unknown_class), (4, 0));
    }

    #[test]
    fn seeding_is_train_one_on_each_clue() {
        let clues: [(&[f32], &str); 3] =
            [(&[0.0, 1.0], "x"), (&[1.0, 0.0], "y"), (&[0.5, 0.5], "z")];
        let mut seeded = net(2);
        let outcomes = seeded.seed_with(clues).unwrap();
        assert!(outcomes.iter().all(|o| o.committed));
        let mut manual = net(2);
        for (f, l) in clues {
            manual.train_one(f, l).unwrap();
        }
        assert_eq!(seeded, manual);
        let bad: [(&[f32], &str); 2] = [(&[0.0, 1.0], "x"), (&[0.0, 7.0], "x")];
        let e = net(2).seed_with(bad).unwrap_err();
        assert_eq!(
            e,
            ArtmapError::Input(PatternError::OutOfRange {
                row: Some(1),
                column: 1,
                value: 7.0
            })
        );
        assert!(e.to_string().starts_with("pattern 1, feature 1"));
    }

    #[test]
    fn shuffled_training_is_reproducible() {
        let mut d = Dataset::new(2).unwrap();
        for i in 0..60 {
            let x = (i as f32 * 0.618).fract();
            let y = (i as f32 * 0.377).fract();
            d.push(&[x, y], if x > y { "a" } else { "b" }).unwrap();
        }
        assert_eq!(shuffled_order(60, 5), shuffled_order(60, 5));
        assert_ne!(shuffled_order(60, 5), shuffled_order(60, 6));
        let config = TrainConfig {
            order_seed: Some(9),
            ..TrainConfig::default()
        };
        let run = || {
            let mut n = net(2);
            let h = n.train(&d, &config).unwrap();
            (n, h)
        };
        let (a, ha) = run();
        let (b, hb) = run();
        assert_eq!(bits(&a), bits(&b));
        assert_eq!(ha, hb);
        assert!(ha.last().unwrap().converged());
    }
}
