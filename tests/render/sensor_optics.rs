//! Guards the camera's optics and exposure on real renders, each against the physics it
//! claims: the lens spreads an edge by `sensor.lens_blur_px`; light over full scale blooms
//! into a halo round an LED while its saturated core (the pixels above GL 245, which the
//! recognizer takes for the LED's size) stays the LED's own; a belt running during the
//! exposure smears what rides it by speed x shutter time x scale, and a stopped belt (the
//! cell's frames) smears nothing. The blur is also checked against `imageproc`'s.

use glam::{Quat, Vec3};
use image::{GrayImage, ImageBuffer, Luma};
use twin::cell::camera::{render_zone, zone_snapshot};
use twin::render::{Lighting, Renderer};
use twin::scene::snapshot::{BodyKind, BodyPose, Snapshot};
use twin::scene::{DEFAULT_SCENE_TOML, Scene};
use twin::shape::{Class, Shape};

/// The default scene with `edits` (each `key = value` line replaced by another).
fn scene_with(edits: &[(&str, &str)]) -> Scene {
    let mut text = DEFAULT_SCENE_TOML.to_string();
    for (from, to) in edits {
        assert!(text.contains(from), "{from}");
        text = text.replace(from, to);
    }
    Scene::from_toml_str(&text, "edited").unwrap()
}

/// A linear, noiseless, flat-field sensor (gamma 1, no noise, no vignetting, no bloom),
/// so that grey levels are proportional to the light the optics deliver.
const LINEAR: [(&str, &str); 5] = [
    ("gamma = 0.8", "gamma = 1.0"),
    ("vignetting = 0.15", "vignetting = 0.0"),
    ("read_noise = 1.0", "read_noise = 0.0"),
    ("shot_noise = 2.0", "shot_noise = 0.0"),
    ("bloom_strength = 1.0", "bloom_strength = 0.0"),
];

fn render(scene: &Scene, snapshot: &Snapshot, seed: u64) -> GrayImage {
    let mut r = Renderer::new().unwrap();
    let lights = Lighting::nominal(scene, 1.0);
    r.render(scene, 1, snapshot, &lights, seed).unwrap()
}

fn empty() -> Snapshot {
    Snapshot::default()
}

/// The standard deviation of the line spread across the far rail's edge (the belt meets
/// the rail along image x near the top of zone 1): the differences of the edge profile,
/// averaged over the columns, are the line spread function.
fn edge_spread_px(img: &GrayImage) -> f64 {
    // The far belt edge: the rows where the column mean jumps most.
    let mean_row = |y: u32| {
        (20..620)
            .map(|x| img.get_pixel(x, y)[0] as f64)
            .sum::<f64>()
            / 600.0
    };
    let rows: Vec<f64> = (30..110).map(mean_row).collect();
    let d: Vec<f64> = rows.windows(2).map(|w| w[0] - w[1]).collect();
    let peak = (0..d.len())
        .max_by(|&a, &b| d[a].abs().total_cmp(&d[b].abs()))
        .unwrap();
    let sign = d[peak].signum();
    let window = peak.saturating_sub(6)..(peak + 7).min(d.len());
    let w: Vec<(f64, f64)> = window.map(|i| (i as f64, (sign * d[i]).max(0.0))).collect();
    let total: f64 = w.iter().map(|(_, v)| v).sum();
    let mean = w.iter().map(|(i, v)| i * v).sum::<f64>() / total;
    (w.iter().map(|(i, v)| (i - mean).powi(2) * v).sum::<f64>() / total).sqrt()
}

#[test]
fn the_lens_spreads_an_edge_by_its_sigma() {
    // Brighter, so that the rail edge spans some 70 grey levels.
    let base = [LINEAR.as_slice(), &[("exposure = 1.0", "exposure = 2.5")]].concat();
    let sharp = edge_spread_px(&render(
        &scene_with(
            &[
                base.as_slice(),
                &[("lens_blur_px = 0.7", "lens_blur_px = 0.0")],
            ]
            .concat(),
        ),
        &empty(),
        1,
    ));
    // A point-sampled step has no spread.
    assert!(sharp < 0.15, "sharp edge spread {sharp:.3} px");
    for sigma in [0.7, 1.5] {
        let scene = scene_with(
            &[
                base.as_slice(),
                &[("lens_blur_px = 0.7", &format!("lens_blur_px = {sigma}"))],
            ]
            .concat(),
        );
        let s = edge_spread_px(&render(&scene, &empty(), 1));
        assert!(
            (s - sigma).abs() < 0.08,
            "lens sigma {sigma} px: the edge spreads by {s:.3} px"
        );
    }
}

#[test]
fn the_lens_blur_matches_imageproc() {
    // The same frame, sharp and through the lens; nothing in it over full scale, so the
    // sensor is linear there and the blur can be redone on the sharp frame.
    let dim = [LINEAR.as_slice(), &[("exposure = 1.0", "exposure = 0.6")]].concat();
    let snapshot = zone_snapshot(&Scene::default(), 1, 5).unwrap();
    let sharp = render(
        &scene_with(
            &[
                dim.as_slice(),
                &[("lens_blur_px = 0.7", "lens_blur_px = 0.0")],
            ]
            .concat(),
        ),
        &snapshot,
        1,
    );
    assert!(
        sharp.as_raw().iter().all(|&v| v < 250),
        "the frame saturates"
    );
    let as_f32: ImageBuffer<Luma<f32>, Vec<f32>> =
        ImageBuffer::from_fn(640, 480, |x, y| Luma([sharp.get_pixel(x, y)[0] as f32]));
    let compare = |a: &GrayImage, b: &ImageBuffer<Luma<f32>, Vec<f32>>| {
        let (mut sum, mut worst, mut n) = (0.0f64, 0.0f64, 0.0f64);
        // The interior: imageproc and the renderer both clamp at the border, but the
        // frame's edge rows carry the same content either way.
        for y in 8..472 {
            for x in 8..632 {
                let d = (a.get_pixel(x, y)[0] as f64 - b.get_pixel(x, y)[0] as f64).abs();
                sum += d;
                worst = worst.max(d);
                n += 1.0;
            }
        }
        (sum / n, worst)
    };
    for sigma in [0.7f32, 1.5] {
        let blurred = render(
            &scene_with(
                &[
                    dim.as_slice(),
                    &[("lens_blur_px = 0.7", &format!("lens_blur_px = {sigma}"))],
                ]
                .concat(),
            ),
            &snapshot,
            1,
        );
        // imageproc's Gaussian (sampled, cut at 2 sigma and renormalised): the same
        // blur up to the kernel's cut and its exact weights.
        let reference = imageproc::filter::gaussian_blur_f32(&as_f32, sigma);
        let (mean, worst) = compare(&blurred, &reference);
        // imageproc's three-tap Gaussian for sigma 0.7 has a variance of 0.41 px^2,
        // ours 0.49 (the key's): on the sharpest edges (some 150 grey levels) they part
        // by a few grey levels.
        eprintln!("sigma {sigma}: imageproc's Gaussian: mean {mean:.3}, worst {worst}");
        assert!(
            mean < 0.2 && worst < 9.0,
            "sigma {sigma}: {mean:.3} grey levels off imageproc's Gaussian on average, {worst} at worst"
        );
        // The kernel sensor.wgsl documents, through imageproc's separable filter: the same
        // up to the 8-bit rounding of both frames.
        let w: Vec<f32> = if sigma <= 0.75 {
            let a = sigma * sigma / 2.0;
            vec![a, 1.0 - 2.0 * a, a]
        } else {
            documented_kernel(sigma as f64)
        };
        let exact = imageproc::filter::separable_filter_equal(&as_f32, &w);
        let (mean, worst) = compare(&blurred, &exact);
        eprintln!("sigma {sigma}: the documented kernel: mean {mean:.3}, worst {worst}");
        assert!(
            mean < 0.3 && worst <= 1.5,
            "sigma {sigma}: {mean:.3} grey levels off the documented kernel on average, {worst} at worst"
        );
    }
}

/// The documented kernel for sigma > 0.75 px: a Gaussian sampled out to
/// R = ceil(2 sigma - 0.5), its width set so that the cut kernel's variance is sigma^2.
fn documented_kernel(sigma: f64) -> Vec<f32> {
    let r = (2.0 * sigma - 0.5).ceil() as i64;
    let kernel = |s: f64| -> Vec<f64> {
        let w: Vec<f64> = (-r..=r)
            .map(|i| (-(i * i) as f64 / (2.0 * s * s)).exp())
            .collect();
        let t: f64 = w.iter().sum();
        w.into_iter().map(|v| v / t).collect()
    };
    let variance = |w: &[f64]| {
        w.iter()
            .enumerate()
            .map(|(k, v)| ((k as i64 - r) as f64).powi(2) * v)
            .sum::<f64>()
    };
    // Bisection on the width, as documented.
    let (mut lo, mut hi) = (0.5 * sigma, 4.0 * sigma);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if variance(&kernel(mid)) < sigma * sigma {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    kernel(0.5 * (lo + hi))
        .into_iter()
        .map(|v| v as f32)
        .collect()
}

/// Mean grey level of the pixels whose centres lie between `r0` and `r1` px of `c`.
fn ring_mean(img: &GrayImage, c: [f64; 2], r0: f64, r1: f64) -> f64 {
    let (mut sum, mut n) = (0.0, 0.0);
    let reach = r1.ceil() as i64 + 1;
    for y in (c[1] as i64 - reach)..=(c[1] as i64 + reach) {
        for x in (c[0] as i64 - reach)..=(c[0] as i64 + reach) {
            let d = (x as f64 + 0.5 - c[0]).hypot(y as f64 + 0.5 - c[1]);
            if d >= r0 && d < r1 {
                sum += img.get_pixel(x as u32, y as u32)[0] as f64;
                n += 1.0;
            }
        }
    }
    sum / n
}

#[test]
fn leds_bloom_but_their_saturated_core_keeps_their_size() {
    let scene = Scene::default();
    let dark = scene_with(&[("bloom_strength = 1.0", "bloom_strength = 0.0")]);
    for zone in [1usize, 2] {
        for gain in [0.5, 1.0, 1.4] {
            let (img, truth) = render_zone(&scene, zone, 7, gain).unwrap();
            let (plain, _) = render_zone(&dark, zone, 7, gain).unwrap();
            let radius_px = 0.5 * scene.leds.diameter_mm.0 * truth.scale_px_per_mm;
            for c in truth.leds_px {
                let what = format!("zone {zone} gain {gain} LED at {c:?}");
                // The halo: the ring just outside the LED stands above the far surround,
                // and above the same ring without bloom (the lens's own tail).
                let near = ring_mean(&img, c, radius_px + 0.5, radius_px + 2.5);
                let far = ring_mean(&img, c, radius_px + 8.0, radius_px + 12.0);
                let near_plain = ring_mean(&plain, c, radius_px + 0.5, radius_px + 2.5);
                let far_plain = ring_mean(&plain, c, radius_px + 8.0, radius_px + 12.0);
                eprintln!(
                    "{what}: ring {near:.1} (without bloom {near_plain:.1}), surround {far:.1}"
                );
                assert!(
                    near > far + 12.0,
                    "{what}: halo {near:.1} vs surround {far:.1}"
                );
                assert!(
                    near > near_plain + 8.0,
                    "{what}: ring {near:.1} with bloom, {near_plain:.1} without"
                );
                assert!(
                    (far - far_plain).abs() < 1.5,
                    "{what}: the halo reaches far"
                );
                // The saturated core: the pixels above GL 245 round the LED.
                let reach = radius_px as i64 + 8;
                let core = ((c[1] as i64 - reach)..=(c[1] as i64 + reach))
                    .flat_map(|y| {
                        ((c[0] as i64 - reach)..=(c[0] as i64 + reach)).map(move |x| (x, y))
                    })
                    .filter(|&(x, y)| img.get_pixel(x as u32, y as u32)[0] > 245)
                    .count() as f64;
                let disc = std::f64::consts::PI * radius_px * radius_px;
                // The pairing rule takes the core's equivalent diameter for the LED's
                // 3 mm: within about 6% of it, the area within 0.89-1.13 of the disc's.
                assert!(
                    (0.89..=1.13).contains(&(core / disc)),
                    "{what}: core {core} px against the disc's {disc:.1}"
                );
            }
        }
    }
}

/// A square peg on the belt at (x, y) mm, its edges along the axes, moving at `v` mm/s.
fn peg_at(x: f32, v: f32) -> BodyPose {
    BodyPose {
        kind: BodyKind::Peg {
            shape: Shape::new(Class::Square, 25.0),
            length_mm: 40.0,
        },
        position_mm: Vec3::new(x, -200.0, 80.0),
        rotation: Quat::IDENTITY,
        velocity_mm_s: Vec3::new(v, 0.0, 0.0),
    }
}

/// The box filter of length `len` px along x of row `y` (partly covered ends weighed by
/// their overlap, clamped at the border).
fn box_row(img: &GrayImage, y: u32, len: f64) -> Vec<f64> {
    let w = img.width() as i64;
    let at = |x: i64| img.get_pixel(x.clamp(0, w - 1) as u32, y)[0] as f64;
    let b = 0.5 * len;
    (0..w)
        .map(|x| {
            if len == 0.0 {
                return at(x);
            }
            let k1 = (b + 0.5).floor() as i64;
            let mut s = 0.0;
            for k in -k1..=k1 {
                let wk = (b.min(k as f64 + 0.5) - (-b).max(k as f64 - 0.5)).max(0.0);
                s += wk * at(x + k);
            }
            s / len
        })
        .collect()
}

#[test]
fn a_running_belt_smears_by_speed_times_shutter_and_a_stopped_one_does_not() {
    // No lens blur and no noise: only the motion spreads the edges.
    let scene = scene_with(
        &[
            LINEAR.as_slice(),
            &[("lens_blur_px = 0.7", "lens_blur_px = 0.0")],
        ]
        .concat(),
    );
    let speed = 50.0f32;
    let stopped = Snapshot {
        time_s: 0.0,
        belt_speed_mm_s: 0.0,
        bodies: vec![peg_at(0.0, 0.0)],
    };
    let running = Snapshot {
        time_s: 0.0,
        belt_speed_mm_s: speed as f64,
        bodies: vec![peg_at(0.0, speed)],
    };
    let still = render(&scene, &stopped, 3);
    let moved = render(&scene, &running, 3);
    assert_ne!(still.as_raw(), moved.as_raw());
    // The rails and the LEDs do not move: their rows are untouched.
    for y in [20u32, 30, 440, 460] {
        for x in 0..640 {
            assert_eq!(still.get_pixel(x, y), moved.get_pixel(x, y), "({x}, {y})");
        }
    }
    // Across the peg (its top and its shadow on the belt), the moving frame is the still
    // one box-filtered along x by the smear: 50 mm/s for 1/60 s at the top's 3.48 px/mm
    // (2.90 px), the belt's 3.2 px/mm (2.67 px).
    let t = scene.sensor.exposure_time_s.0;
    let expect_top = speed as f64 * t * scene.camera.focal_px.0 / (560.0 - 100.0);
    let expect_belt = speed as f64 * t * scene.camera.focal_px.0 / (560.0 - 60.0);
    let rows: Vec<u32> = (200..280).step_by(4).collect();
    let misfit = |len: f64| -> f64 {
        rows.iter()
            .map(|&y| {
                let b = box_row(&still, y, len);
                (200..440)
                    .map(|x| (b[x] - moved.get_pixel(x as u32, y)[0] as f64).powi(2))
                    .sum::<f64>()
            })
            .sum()
    };
    let (mut best, mut best_len) = (f64::INFINITY, 0.0);
    for k in 0..=300 {
        let len = k as f64 * 0.02;
        let m = misfit(len);
        if m < best {
            (best, best_len) = (m, len);
        }
    }
    assert!(
        best_len > expect_belt - 0.25 && best_len < expect_top + 0.25,
        "the smear fits {best_len:.2} px; expected {expect_belt:.2}-{expect_top:.2} px"
    );
    assert!(misfit(0.0) > 10.0 * best, "the moving frame is not smeared");

    // The cell grabs its frames with the belt stopped and the pegs at rest: no smear.
    let cell = Scene::default();
    let snap = zone_snapshot(&cell, 1, 4).unwrap();
    assert_eq!(snap.belt_speed_mm_s, 0.0);
    assert!(snap.bodies.iter().all(|b| b.velocity_mm_s.length() < 1.0));
    let mut frozen = snap.clone();
    for b in &mut frozen.bodies {
        b.velocity_mm_s = Vec3::ZERO;
    }
    assert_eq!(
        render(&cell, &snap, 9).as_raw(),
        render(&cell, &frozen, 9).as_raw()
    );
}

#[test]
fn the_pegs_ride_a_running_belt_at_its_speed_in_the_snapshot() {
    // What the physics gives the camera when it grabs on a running belt.
    let scene = Scene::default();
    let mut world = twin::physics::World::new(&scene, 2).unwrap();
    world.settle(1.0).unwrap();
    for _ in 0..300 {
        world.step();
    }
    let snap = world.snapshot();
    assert_eq!(snap.belt_speed_mm_s, scene.conveyor.speed_mm_s.0);
    for b in snap
        .bodies
        .iter()
        .filter(|b| matches!(b.kind, BodyKind::Peg { .. }))
    {
        assert!(
            (b.velocity_mm_s.x as f64 - 50.0).abs() < 1.0,
            "{:?}",
            b.velocity_mm_s
        );
    }
    // Rendered, it is smeared, and the same seed gives the same bytes.
    let a = render(&scene, &snap, 11);
    let b = render(&scene, &snap, 11);
    assert_eq!(a.as_raw(), b.as_raw());
}
