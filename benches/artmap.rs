//! Speed of the Fuzzy ARTMAP hot path on chapter-sized data: 2808 CFD&POSE-like patterns
//! of 185 values (chapter 7.1), three part classes.
//!
//! Targets (release, one core): <= 1.5 us per training pattern over an epoch with up to
//! 32 categories, <= 1 us per classification. Criterion reports the epoch benchmarks per
//! epoch and, through the throughput, per pattern.

use std::hint::black_box;

use criterion::{BatchSize, Criterion, Throughput, criterion_group, criterion_main};
use twin::artmap::{Dataset, FuzzyArtmap, Params, shuffled_order, synth};

const PATTERNS: usize = 2808;
const DATA_SEED: u64 = 2808;
const ORDER_SEED: u64 = 7;

/// The two settings timed: the defaults, and a vigilance at which the network settles
/// at 28 categories, near the chapter's 32.
const SETTINGS: [(&str, f32); 2] = [("rho0", 0.0), ("rho0.87", 0.87)];

/// A network trained for three epochs, as in chapter 7.1; later epochs start from it.
fn trained_network(data: &Dataset, rho_bar: f32) -> FuzzyArtmap {
    let mut net =
        FuzzyArtmap::new(data.dimension(), Params::with_vigilance(rho_bar)).expect("valid params");
    for epoch in 0..3u64 {
        let stats = net
            .train_epoch_shuffled(data, ORDER_SEED + epoch)
            .expect("valid data");
        eprintln!(
            "rho_bar {rho_bar}, epoch {}: on-line accuracy {:.4}, {} categories, {} changed",
            epoch + 1,
            stats.accuracy_before_learning,
            stats.categories,
            stats.changed
        );
    }
    assert!(net.categories() <= 32, "{} categories", net.categories());
    net
}

fn bench_artmap(c: &mut Criterion) {
    let data = synth::cfd_pose(PATTERNS, DATA_SEED);
    let order = shuffled_order(data.len(), ORDER_SEED + 3);

    let mut group = c.benchmark_group("artmap_train_epoch_2808x185");
    group.throughput(Throughput::Elements(PATTERNS as u64));
    let mut most = None;
    for (name, rho_bar) in SETTINGS {
        let fresh = FuzzyArtmap::new(data.dimension(), Params::with_vigilance(rho_bar))
            .expect("valid params");
        let trained = trained_network(&data, rho_bar);
        group.bench_function(format!("first_epoch_{name}"), |b| {
            b.iter_batched(
                || fresh.clone(),
                |mut net| black_box(net.train_epoch(&data, &order).expect("valid data")),
                BatchSize::SmallInput,
            )
        });
        group.bench_function(
            format!("fourth_epoch_{name}_{}cat", trained.categories()),
            |b| {
                b.iter_batched(
                    || trained.clone(),
                    |mut net| black_box(net.train_epoch(&data, &order).expect("valid data")),
                    BatchSize::SmallInput,
                )
            },
        );
        most = Some(trained);
    }
    group.finish();

    let trained = most.expect("at least one setting");
    let mut group = c.benchmark_group(format!("artmap_classify_185_{}cat", trained.categories()));
    group.bench_function("predict_one", |b| {
        let mut i = 0;
        b.iter(|| {
            i = (i + 1) % data.len();
            black_box(trained.predict(black_box(data.row(i))))
        })
    });
    group.throughput(Throughput::Elements(PATTERNS as u64));
    group.bench_function("predict_all_2808", |b| {
        b.iter(|| {
            let mut hits = 0usize;
            for (row, class) in data.iter() {
                let p = trained.predict(black_box(row)).expect("trained");
                hits += usize::from(trained.label_name(p.label) == Some(class));
            }
            black_box(hits)
        })
    });
    group.finish();
}

criterion_group!(benches, bench_artmap);
criterion_main!(benches);
