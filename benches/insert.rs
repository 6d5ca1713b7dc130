//! Wall time of one chamfered insertion per shape (2 mm lateral error, upright), to set
//! against its simulated insertion time TA: the target is a simulation at least 20 times
//! faster than the simulated time.

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use twin::robot::{self, InsertRequest};
use twin::scene::Scene;
use twin::shape::Class;

fn request(shape: Class) -> InsertRequest {
    InsertRequest {
        shape,
        chamfer: true,
        offset_mm: [2.0, 2.0],
        angle_deg: 0.0,
        tilt_deg: 0.0,
        seed: 1,
    }
}

fn bench(c: &mut Criterion) {
    let scene = Scene::default();
    let mut group = c.benchmark_group("insert");
    group.sample_size(10);
    for shape in Class::ALL {
        let req = request(shape);
        match robot::insert(&scene, &req) {
            Ok(r) => eprintln!(
                "{shape}: simulated TA {:.3} s, {} motion steps, success {}",
                r.ta_s, r.steps, r.success
            ),
            Err(e) => eprintln!("{shape}: {e:#}"),
        }
        group.bench_function(shape.name(), |b| {
            b.iter(|| robot::insert(black_box(&scene), black_box(&req)).map(|r| r.ta_s))
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
