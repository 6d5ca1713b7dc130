//! Guards reproducibility: a classifier whose weights depend on anything but its data,
//! its parameters and an explicit order seed (a hash map's order, an unseeded generator,
//! a CPU-specific code path) cannot be re-created from a recorded experiment. Same seed
//! and same order must give the same weights, bit for bit.

use twin::artmap::{FuzzyArtmap, Params, TrainConfig, shuffled_order, synth};

fn train(seed: u64) -> FuzzyArtmap {
    let data = synth::cfd_pose(600, 77);
    let mut net = FuzzyArtmap::new(data.dimension(), Params::with_vigilance(0.87)).unwrap();
    let config = TrainConfig {
        max_epochs: 3,
        order_seed: Some(seed),
        stop_when_converged: false,
    };
    net.train(&data, &config).unwrap();
    net
}

#[test]
fn same_seed_same_weights() {
    let (a, b) = (train(42), train(42));
    assert_eq!(a.to_json_string(), b.to_json_string());
    assert_eq!(a, b);
}

#[test]
fn another_seed_gives_another_order_and_network() {
    assert_ne!(shuffled_order(600, 42), shuffled_order(600, 43));
    assert_ne!(train(42).to_json_string(), train(43).to_json_string());
}

#[test]
fn explicit_orders_reproduce_seeded_training() {
    let data = synth::cfd_pose(300, 5);
    let mut by_seed = FuzzyArtmap::new(185, Params::default()).unwrap();
    let stats = by_seed.train_epoch_shuffled(&data, 9).unwrap();
    let mut by_order = FuzzyArtmap::new(185, Params::default()).unwrap();
    assert_eq!(
        by_order
            .train_epoch(&data, &shuffled_order(300, 9))
            .unwrap(),
        stats
    );
    assert_eq!(by_seed, by_order);
}

#[test]
fn the_shuffle_is_pinned() {
    // ChaCha8 from seed 0 over 10 patterns: if rand or rand_chacha changes its stream,
    // recorded experiments no longer replay, and this says so.
    assert_eq!(shuffled_order(10, 0), PINNED_ORDER);
}

const PINNED_ORDER: [usize; 10] = [2, 8, 6, 1, 9, 5, 7, 4, 0, 3];
