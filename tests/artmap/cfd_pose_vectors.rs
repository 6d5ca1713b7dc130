//! Guards the chapter's training result (7.1) on CFD&POSE vectors from drawn frames:
//! 2808 patterns of the three shapes (sizes 20-30 mm, random rotations, positions and
//! light) must all be learnt in at most 5 epochs with at most 64 categories (the chapter:
//! 3 epochs, 32 neurons), and a fresh test set of the same kind classified at >= 99%.
//! A descriptor that stops being invariant, a normalisation that leaks the answer or
//! scatters the classes, or a learning bug would break one of these.

use twin::artmap::{FuzzyArtmap, Params};
use twin::dataset::generate;
use twin::network::{ArtmapClassifier, FeatureScale};
use twin::vision::Classifier;

#[test]
fn fuzzy_artmap_learns_2808_cfd_pose_patterns() {
    let scale = FeatureScale::default();
    let train = generate(2808, 1, 2).expect("training set");
    let test = generate(936, 2, 2).expect("test set");
    let train_set = twin::dataset::Sample::artmap_dataset(&train, &scale).unwrap();
    let test_set = twin::dataset::Sample::artmap_dataset(&test, &scale).unwrap();
    let mut net = FuzzyArtmap::new(train_set.dimension(), Params::default()).unwrap();
    let mut epochs = Vec::new();
    for epoch in 0..5u64 {
        let stats = net.train_epoch_shuffled(&train_set, 1000 + epoch).unwrap();
        let fit = net.evaluate(&train_set).unwrap();
        eprintln!(
            "epoch {}: on-line accuracy {:.4}, training-set accuracy {:.4}, categories {}",
            epoch + 1,
            stats.accuracy_before_learning,
            fit.accuracy,
            stats.categories
        );
        epochs.push((stats, fit));
        if stats.converged() {
            break;
        }
    }
    let (last, fit) = epochs.last().unwrap();
    assert_eq!(
        fit.accuracy, 1.0,
        "all 2808 patterns learnt within 5 epochs"
    );
    assert!(last.categories <= 64, "{} categories", last.categories);
    let eval = net.evaluate(&test_set).unwrap();
    eprintln!(
        "fresh test set: {} of {} correct ({:.4})",
        eval.correct, eval.patterns, eval.accuracy
    );
    assert!(eval.accuracy >= 0.99);

    // The same network behind the vision stage's Classifier trait agrees with it.
    let classifier = ArtmapClassifier::new(net, scale).unwrap();
    let agree = test
        .iter()
        .filter(|s| classifier.classify(&s.descriptor).class == s.class)
        .count();
    assert_eq!(agree, eval.correct);
}
