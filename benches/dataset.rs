//! `twin dataset --source render` speed: a 60-pattern rendered set (20 frames, PNG,
//! truth JSON, COCO and CSV, manifest) built from nothing into a fresh directory with 2
//! jobs, each with its own renderer. Target: >= 50 patterns per second, i.e. a median of
//! at most 1.2 s per set (renderer start-up included).

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use twin::dataset::store::{self, Arguments, Formats};
use twin::dataset::{DatasetSpec, Source};
use twin::scene::{DEFAULT_SCENE_TOML, Scene};

fn rendered_set(c: &mut Criterion) {
    if twin::render::Renderer::new().is_err() {
        eprintln!("no graphics adapter: the dataset bench is skipped");
        return;
    }
    let scene = Scene::default();
    let spec = DatasetSpec {
        patterns: 60,
        ..DatasetSpec::new(Source::Render)
    };
    let args = Arguments::new(&spec, Formats::ALL, DEFAULT_SCENE_TOML);
    let root = std::env::temp_dir().join(format!("twin-bench-dataset-{}", std::process::id()));
    let mut g = c.benchmark_group("dataset");
    g.sample_size(10);
    g.throughput(Throughput::Elements(spec.patterns as u64));
    let mut run = 0;
    g.bench_function("render 60 patterns, 2 jobs, all formats", |b| {
        b.iter(|| {
            run += 1;
            let dir = root.join(run.to_string());
            let outcome = store::build(&dir, &args, &scene, 2, &|_| {}).expect("dataset");
            assert_eq!(outcome.manifest.counts.patterns, 60);
            std::fs::remove_dir_all(&dir).expect("clean up");
        })
    });
    g.finish();
    let _ = std::fs::remove_dir_all(&root);
}

criterion_group!(benches, rendered_set);
criterion_main!(benches);
