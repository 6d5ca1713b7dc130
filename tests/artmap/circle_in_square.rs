//! Guards against a Fuzzy ARTMAP that is subtly wrong (choice, vigilance, match tracking
//! or fast learning off by a detail) yet still passes toy tests: it must reproduce the
//! behaviour of Carpenter et al.'s (1992) circle-in-the-square benchmark, where accuracy
//! after one fast-learning epoch is above 90 % at 1000 points and grows with the training
//! set, and where a higher vigilance gives more categories.

use twin::artmap::{FuzzyArtmap, Params, synth};

const TRAIN_SEED: u64 = 1992;
const TEST_SEED: u64 = 2024;

/// One epoch over `n` fresh points in their drawing order; (test accuracy, categories).
fn one_epoch(n: usize, params: Params) -> (f64, usize) {
    let train = synth::circle_in_square(n, TRAIN_SEED);
    let test = synth::circle_in_square(10_000, TEST_SEED);
    let mut net = FuzzyArtmap::new(2, params).unwrap();
    let order: Vec<usize> = (0..train.len()).collect();
    net.train_epoch(&train, &order).unwrap();
    (net.evaluate(&test).unwrap().accuracy, net.categories())
}

#[test]
fn accuracy_exceeds_90_percent_at_1000_points_and_grows_with_training() {
    let mut results = Vec::new();
    for n in [100, 1000, 10_000] {
        let (accuracy, categories) = one_epoch(n, Params::default());
        eprintln!("{n:>6} training points: test accuracy {accuracy:.4}, {categories} categories");
        results.push((accuracy, categories));
    }
    let (a100, _) = results[0];
    let (a1000, _) = results[1];
    let (a10000, _) = results[2];
    assert!(a1000 >= 0.90, "accuracy after 1000 points {a1000}");
    assert!(
        a10000 > a100,
        "10000 points {a10000} should beat 100 points {a100}"
    );
    // Small noise is allowed between neighbouring sizes, not a drop of a percent.
    assert!(a1000 > a100 - 0.01 && a10000 > a1000 - 0.01, "{results:?}");
}

#[test]
fn categories_grow_with_vigilance() {
    let counts: Vec<usize> = [0.0, 0.5, 0.8, 0.9]
        .iter()
        .map(|&rho| {
            let (accuracy, categories) = one_epoch(1000, Params::with_vigilance(rho));
            eprintln!("rho_bar {rho}: {categories} categories, test accuracy {accuracy:.4}");
            categories
        })
        .collect();
    assert!(counts.windows(2).all(|w| w[0] <= w[1]), "{counts:?}");
    assert!(counts[3] > counts[0], "{counts:?}");
}

#[test]
fn more_epochs_learn_the_training_set_completely() {
    let train = synth::circle_in_square(1000, TRAIN_SEED);
    let mut net = FuzzyArtmap::new(2, Params::default()).unwrap();
    let history = net.train(&train, &Default::default()).unwrap();
    let last = history.last().unwrap();
    assert!(last.converged(), "{history:?}");
    assert!(history.len() < 20, "{} epochs", history.len());
    let seen = net.evaluate(&train).unwrap();
    assert!(
        seen.accuracy >= 0.99,
        "training-set accuracy {}",
        seen.accuracy
    );
}
