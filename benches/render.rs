//! Benchmarks of the two per-frame costs of the twin: rendering one 640x480 frame with
//! shadows, the lens blur and the LED bloom, and reading it back (target: median <= 10 ms
//! on lavapipe), and one physics step of the cell with three pegs riding the belt
//! (target: median <= 0.5 ms). A frame grabbed from the running belt adds the motion pass;
//! the servo's first look draws only the LEDs' windows.

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use std::time::{Duration, Instant};
use twin::cell::camera::{render_zone_with, zone_snapshot};
use twin::physics::World;
use twin::render::{CameraModel, FrameWindow, Lighting, Renderer};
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

/// The cost of the optics: zone 1 without the lens blur and the bloom, then with each
/// alone (the frame before the optics were added, and each one's share); and with all of
/// them and the chapter cell's lens distortion (its own pass, reading a map drawn once
/// per lens), whose share is that less `render_readback_640x480_shadows_zone1`.
fn render_optics(c: &mut Criterion) {
    let Ok(mut renderer) = Renderer::new() else {
        return;
    };
    let (lens, bloom) = ("lens_blur_px = 0.7", "bloom_strength = 1.0");
    let variants = [
        (
            "none",
            [(lens, "lens_blur_px = 0"), (bloom, "bloom_strength = 0")],
        ),
        ("lens", [(bloom, "bloom_strength = 0"), ("", "")]),
        ("bloom", [(lens, "lens_blur_px = 0"), ("", "")]),
        (
            "chapter_lens",
            [
                (
                    "msaa = 1\n",
                    "msaa = 1\ndistortion = [-0.08, 0.05, 0.0003, -0.0002]\n",
                ),
                ("", ""),
            ],
        ),
    ];
    for (name, edits) in variants {
        let mut text = twin::scene::DEFAULT_SCENE_TOML.to_string();
        for (from, to) in edits.iter().filter(|(from, _)| !from.is_empty()) {
            text = text.replace(from, to);
        }
        let scene = Scene::from_toml_str(&text, "optics variant").expect("scene");
        let snapshot = zone_snapshot(&scene, 1, 1).expect("snapshot");
        let lighting = Lighting::draw(&scene, 1, 1.0);
        renderer
            .render(&scene, 1, &snapshot, &lighting, 1)
            .expect("render");
        let mut seed = 0u64;
        c.bench_function(&format!("render_readback_zone1_optics_{name}"), |b| {
            b.iter(|| {
                seed += 1;
                black_box(
                    renderer
                        .render(&scene, 1, &snapshot, &lighting, seed)
                        .expect("render"),
                )
            })
        });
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

/// The servo's first look over zone 1: only the windows round the two LEDs (100 px
/// square), which the cell draws before its whole frame.
fn render_servo_windows(c: &mut Criterion) {
    let Ok(mut renderer) = Renderer::new() else {
        return;
    };
    let scene = Scene::default();
    let z = &scene.zones[0];
    let cam = CameraModel::at_zone(&scene, z);
    let windows: Vec<FrameWindow> = scene
        .led_centres_mm(z)
        .iter()
        .filter_map(|&p| cam.project(p))
        .filter_map(|p| FrameWindow::around(p, 50, (cam.width_px, cam.height_px)))
        .collect();
    let snapshot = zone_snapshot(&scene, 1, 1).expect("snapshot");
    let lighting = Lighting::draw(&scene, 1, 1.0);
    renderer
        .render_windows_from(&scene, 1, &cam, &snapshot, &lighting, 1, Some(&windows))
        .expect("render");
    let mut seed = 0u64;
    c.bench_function("render_readback_zone1_servo_windows", |b| {
        b.iter(|| {
            seed += 1;
            black_box(
                renderer
                    .render_windows_from(
                        &scene,
                        1,
                        &cam,
                        &snapshot,
                        &lighting,
                        seed,
                        Some(&windows),
                    )
                    .expect("render"),
            )
        })
    });
}

/// A zone-1 frame grabbed while the belt runs (the motion pass smears the pegs riding it),
/// which the cell itself never takes: it stops the belt first.
fn render_moving(c: &mut Criterion) {
    let Ok(mut renderer) = Renderer::new() else {
        return;
    };
    let scene = Scene::default();
    let mut world = World::new(&scene, 1).expect("world");
    world.settle(1.0).expect("settle");
    for _ in 0..300 {
        world.step();
    }
    let snapshot = world.snapshot();
    let lighting = Lighting::draw(&scene, 1, 1.0);
    renderer
        .render(&scene, 1, &snapshot, &lighting, 1)
        .expect("render");
    c.bench_function("render_readback_640x480_shadows_zone1_belt_running", |b| {
        b.iter(|| {
            black_box(
                renderer
                    .render(&scene, 1, &snapshot, &lighting, 1)
                    .expect("render"),
            )
        })
    });
}

/// The same frame with cheaper settings, to show where the time goes.
fn render_variants(c: &mut Criterion) {
    let Ok(mut renderer) = Renderer::new() else {
        return;
    };
    let text = twin::scene::DEFAULT_SCENE_TOML;
    for (name, from, to) in [
        ("msaa4", "msaa = 1", "msaa = 4"),
        ("shadow2048", "shadow_map_px = 512", "shadow_map_px = 2048"),
    ] {
        let scene = Scene::from_toml_str(&text.replace(from, to), name).expect("variant");
        let snapshot = zone_snapshot(&scene, 1, 1).expect("snapshot");
        let lighting = Lighting::draw(&scene, 1, 1.0);
        renderer
            .render(&scene, 1, &snapshot, &lighting, 1)
            .expect("render");
        c.bench_function(
            &format!("render_readback_640x480_shadows_zone1_{name}"),
            |b| {
                b.iter(|| {
                    black_box(
                        renderer
                            .render(&scene, 1, &snapshot, &lighting, 1)
                            .expect("render"),
                    )
                })
            },
        );
    }
}

/// With `TWIN_TIMING_MIN=1`: the minimum over 40 frames of each variant, which is less
/// sensitive than the median to other processes competing for the two cores.
fn render_min_times(_c: &mut Criterion) {
    if std::env::var("TWIN_TIMING_MIN").is_err() {
        return;
    }
    let Ok(mut renderer) = Renderer::new() else {
        return;
    };
    let text = twin::scene::DEFAULT_SCENE_TOML;
    for (name, edits) in [
        ("default", vec![]),
        ("msaa4", vec![("msaa = 1", "msaa = 4")]),
        (
            "shadow2048",
            vec![("shadow_map_px = 512", "shadow_map_px = 2048")],
        ),
        (
            "shadow64",
            vec![("shadow_map_px = 512", "shadow_map_px = 64")],
        ),
    ] {
        let mut s = text.to_string();
        for (from, to) in edits {
            s = s.replace(from, to);
        }
        let scene = Scene::from_toml_str(&s, name).expect("variant");
        let snapshot = zone_snapshot(&scene, 1, 1).expect("snapshot");
        let lighting = Lighting::draw(&scene, 1, 1.0);
        renderer
            .render(&scene, 1, &snapshot, &lighting, 1)
            .expect("render");
        if name == "default" {
            for zone in [1usize, 2] {
                let mut best = Duration::MAX;
                for seed in 0..10 {
                    let t = Instant::now();
                    black_box(
                        render_zone_with(&mut renderer, &scene, zone, seed, 1.0).expect("render"),
                    );
                    best = best.min(t.elapsed());
                }
                eprintln!(
                    "min render_zone (physics + render + truth) zone {zone}: {:.2} ms",
                    best.as_secs_f64() * 1e3
                );
            }
            let t = Instant::now();
            black_box(World::new(&scene, 0).expect("world"));
            eprintln!("World::new: {:.2} ms", t.elapsed().as_secs_f64() * 1e3);
        }
        let mut best = Duration::MAX;
        for _ in 0..40 {
            let t = Instant::now();
            black_box(
                renderer
                    .render(&scene, 1, &snapshot, &lighting, 1)
                    .expect("render"),
            );
            best = best.min(t.elapsed());
        }
        eprintln!(
            "min render+readback zone 1 {name}: {:.2} ms",
            best.as_secs_f64() * 1e3
        );
    }
}

criterion_group!(
    benches,
    render,
    render_servo_windows,
    physics,
    render_optics,
    render_moving,
    render_variants,
    render_min_times
);
criterion_main!(benches);
