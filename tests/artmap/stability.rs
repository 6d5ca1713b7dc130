//! Guards the stability half of the stability-plasticity property the chapter chose
//! Fuzzy ARTMAP for (4.2): learning a new class on-line must not disturb what the network
//! already knows, and a network trained to convergence with fast learning must not drift
//! when its training set is presented again. A search or update that touches the wrong
//! category, or recodes on a mere re-presentation, fails here.

use twin::artmap::{Dataset, FuzzyArtmap, Params, TrainConfig, synth};

/// Every weight of every category, as bits.
fn weight_bits(net: &FuzzyArtmap) -> Vec<Vec<u32>> {
    (0..net.categories())
        .map(|j| {
            let (u, v) = net.category_weights(j).unwrap();
            u.iter().chain(v).map(|x| x.to_bits()).collect()
        })
        .collect()
}

/// The patterns of `data` whose class is (or is not) `class`.
fn split(data: &Dataset, class: &str) -> (Dataset, Dataset) {
    let (with, without): (Vec<usize>, Vec<usize>) =
        (0..data.len()).partition(|&i| data.class_of(i) == class);
    (data.select(&with), data.select(&without))
}

fn predictions(net: &FuzzyArtmap, data: &Dataset) -> Vec<(usize, usize)> {
    data.iter()
        .map(|(row, _)| {
            let p = net.predict(row).unwrap();
            (p.label, p.category)
        })
        .collect()
}

fn converge(net: &mut FuzzyArtmap, data: &Dataset, seed: u64) {
    let config = TrainConfig {
        order_seed: Some(seed),
        ..TrainConfig::default()
    };
    let history = net.train(data, &config).unwrap();
    assert!(history.last().unwrap().converged(), "{history:?}");
}

/// Trains on all classes but `new_class` to convergence, then teaches `new_class` on-line
/// (one presentation per pattern); returns the network, the old patterns and how many of
/// them changed prediction (class or category).
fn learn_new_class_online(data: &Dataset, new_class: &str) -> (FuzzyArtmap, Dataset, usize) {
    let (new, old) = split(data, new_class);
    let mut net = FuzzyArtmap::new(data.dimension(), Params::default()).unwrap();
    converge(&mut net, &old, 3);
    assert!(net.label_index(new_class).is_none());
    let before = predictions(&net, &old);
    let old_weights = weight_bits(&net);
    let old_labels = net.labels().to_vec();

    for (row, class) in new.iter() {
        net.train_one(row, class).unwrap();
    }
    assert_eq!(net.labels()[..old_labels.len()], old_labels[..]);
    assert_eq!(net.labels().last().map(String::as_str), Some(new_class));
    assert!(net.categories() > old_weights.len());
    // The theorem part: a class never seen before only commits categories, so not one
    // weight of the old categories moved.
    assert_eq!(weight_bits(&net)[..old_weights.len()], old_weights[..]);
    let after = predictions(&net, &old);
    let moved = before.iter().zip(&after).filter(|(b, a)| b != a).count();
    (net, old, moved)
}

#[test]
fn learning_a_new_class_online_keeps_old_predictions() {
    // Size-normalised descriptors (chapter 7.1's final set-up): the new class's
    // categories never capture an old pattern, so every old prediction stands.
    let data = synth::cfd_pose_normalised(900, 11);
    let (net, _, moved) = learn_new_class_online(&data, "radiused_square");
    assert_eq!(moved, 0);
    let later = net.evaluate(&synth::cfd_pose_normalised(300, 12)).unwrap();
    assert!(later.accuracy > 0.98, "{later:?}");
}

#[test]
fn learning_an_overlapping_new_class_keeps_old_weights_and_most_predictions() {
    // Raw descriptors of parts of different sizes: a small square and a large radiused
    // square overlap. The old categories are still untouched, but a new category's box
    // may now win some old patterns (Fuzzy ARTMAP lets boxes of different classes
    // overlap; a later epoch over all classes would match-track them back).
    let data = synth::cfd_pose(900, 11);
    let (mut net, old, moved) = learn_new_class_online(&data, "radiused_square");
    assert!(
        moved * 20 <= old.len(),
        "{moved} of {} old patterns moved",
        old.len()
    );
    eprintln!("{moved} of {} old patterns changed prediction", old.len());
    net.train(&data, &TrainConfig::default()).unwrap();
    assert_eq!(net.evaluate(&old).unwrap().accuracy, 1.0);
}

#[test]
fn a_converged_network_is_unchanged_by_its_training_set() {
    for (data, params) in [
        (synth::cfd_pose(600, 5), Params::default()),
        (synth::cfd_pose(600, 5), Params::with_vigilance(0.87)),
        (synth::circle_in_square(2000, 6), Params::default()),
    ] {
        let mut net = FuzzyArtmap::new(data.dimension(), params).unwrap();
        converge(&mut net, &data, 8);
        let bits = weight_bits(&net);
        let snapshot = net.clone();
        for seed in [100, 101] {
            let stats = net.train_epoch_shuffled(&data, seed).unwrap();
            assert_eq!((stats.changed, stats.committed), (0, 0));
            assert_eq!(stats.categories, bits.len());
        }
        // Pattern by pattern too, in dataset order, through the on-line entry point.
        for (row, class) in data.iter() {
            let outcome = net.train_one(row, class).unwrap();
            assert!(!outcome.changed && !outcome.committed);
        }
        assert_eq!(weight_bits(&net), bits);
        assert_eq!(net, snapshot);
    }
}
