//! Benchmarks of the two per-frame costs of the twin: rendering one 640x480 frame with
//! shadows and reading it back (target: median <= 10 ms on lavapipe), and one physics step
//! of the cell with three pegs riding the belt (target: median <= 0.5 ms).

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use std::time::{Duration, Instant};
use twin::physics::World;
use twin::render::{Lighting, Renderer, zone_snapshot};
use twin::scene::Scene;

fn render(c: &mut Criterion) {
    let scene = Scene::default();
    let mut renderer = match Renderer::new() {
        Ok(r) => r,
        Err(e) => {
            eprintln!("skipping the render benchmark: {e}");
            return;
        }
    };
    eprintln!("adapter: {}", renderer.adapter_description());
    for zone in [1usize, 2] {
        let snapshot = zone_snapshot(&scene, zone, 1).expect("snapshot");
        let lighting = Lighting::draw(&scene, 1, 1.0);
        // The first frame compiles the pipelines: keep it out of the measurement.
        renderer
            .render(&scene, zone, &snapshot, &lighting, 1)
            .expect("render");
        let mut seed = 0u64;
        c.bench_function(
            &format!("render_readback_640x480_shadows_zone{zone}"),
            |b| {
                b.iter(|| {
                    seed += 1;
                    black_box(
                        renderer
                            .render(&scene, zone, &snapshot, &lighting, seed)
                            .expect("render"),
                    )
                })
            },
        );
    }
}

fn physics(c: &mut Criterion) {
    let scene = Scene::default();
    c.bench_function("physics_step_three_pegs_on_belt", |b| {
        b.iter_custom(|iters| {
            let mut total = Duration::ZERO;
            let mut left = iters;
            while left > 0 {
                // A fresh, settled world every 2000 steps keeps the pegs on the belt.
                let mut world = World::new(&scene, 3).expect("world");
                world.settle(1.0).expect("settle");
                for _ in 0..200 {
                    world.step();
                }
                let n = left.min(2000);
                let t = Instant::now();
                for _ in 0..n {
                    world.step();
                }
                total += t.elapsed();
                left -= n;
            }
            total
        })
    });
}

criterion_group!(benches, render, physics);
criterion_main!(benches);
