//! How far the detected target points lie from their exact images, and what the camera
//! calibration recovers, over 20 rendered views of the chapter cell's lens, with each
//! part of the optics turned off in turn; the error along each axis by the fraction of a
//! pixel the distortion pass shifts it by (a bias there is the resampling's). A tool,
//! not a test (docs/calibration.md gives what it measured):
//!
//! ```sh
//! cargo run --example calibration_bias -- checker            # every variant
//! cargo run --example calibration_bias -- circles baseline   # one
//! SUPERSAMPLE=2 cargo run --example calibration_bias -- checker baseline
//! ```
//!
//! `SUPERSAMPLE=n` draws the same views at n times the resolution (focal length and
//! blur scaled) and averages n x n pixels, a sensor pixel integrating over its area.

use twin::calibrate::detect::detect;
use twin::calibrate::target::TargetPattern;
use twin::calibrate::views::{TargetView, render_views, scene_target, scene_with_target};
use twin::calibrate::zhang::{CalibrationOptions, calibrate};
use twin::render::camera::undistort;
use twin::render::{CameraModel, Lighting, Renderer};
use twin::scene::snapshot::{BodyKind, BodyPose, Snapshot};
use twin::scene::{Albedo, Finite, NonNegative, Positive, Scene};

/// A variant's name and what it turns off.
type Variant = (&'static str, fn(&mut Scene));

fn variants() -> Vec<Variant> {
    vec![
        ("baseline", |_| {}),
        ("no_bloom", |s| s.sensor.bloom_strength = NonNegative(0.0)),
        ("no_vignetting", |s| s.sensor.vignetting = Albedo(0.0)),
        ("no_lens_blur", |s| s.sensor.lens_blur_px = NonNegative(0.0)),
        ("no_noise", |s| {
            s.sensor.read_noise = NonNegative(0.0);
            s.sensor.shot_noise = NonNegative(0.0);
        }),
        ("gamma_1", |s| s.sensor.gamma = Positive(1.0)),
        ("no_distortion", |s| s.camera.distortion = [Finite(0.0); 4]),
        ("no_tilt", |s| s.camera.tilt_deg = [Finite(0.0); 2]),
        ("no_sensor_effects", |s| {
            s.sensor.bloom_strength = NonNegative(0.0);
            s.sensor.vignetting = Albedo(0.0);
            s.sensor.read_noise = NonNegative(0.0);
            s.sensor.shot_noise = NonNegative(0.0);
        }),
    ]
}

/// The views redrawn at `n` times the resolution, each n x n block averaged.
fn supersampled(r: &mut Renderer, scene: &Scene, views: &mut [TargetView], n: u32) {
    let target = views[0].truth.target;
    let mut s = scene_with_target(scene, &target);
    s.camera.width_px *= n;
    s.camera.height_px *= n;
    s.camera.focal_px = Positive(s.camera.focal_px.0 * f64::from(n));
    s.sensor.lens_blur_px = NonNegative(s.sensor.lens_blur_px.0 * f64::from(n));
    s.sensor.bloom_radius_px = Positive(s.sensor.bloom_radius_px.0 * f64::from(n));
    let cam = CameraModel::at_zone(&s, &s.zones[0]);
    for v in views.iter_mut() {
        let t = &v.truth;
        let (p, q) = (t.world_position_mm, t.world_rotation_xyzw);
        let snapshot = Snapshot {
            time_s: 0.0,
            belt_speed_mm_s: 0.0,
            bodies: vec![BodyPose {
                kind: BodyKind::Target { target },
                position_mm: glam::Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32),
                rotation: glam::DQuat::from_xyzw(q[0], q[1], q[2], q[3]).as_quat(),
                velocity_mm_s: glam::Vec3::ZERO,
            }],
        };
        let lighting = Lighting::draw(&s, t.seed, 1.0);
        let big = r
            .render_from(&s, 1, &cam, &snapshot, &lighting, t.seed)
            .unwrap();
        v.image = image::GrayImage::from_fn(big.width() / n, big.height() / n, |x, y| {
            let mut sum = 0u32;
            for dy in 0..n {
                for dx in 0..n {
                    sum += u32::from(big.get_pixel(x * n + dx, y * n + dy)[0]);
                }
            }
            image::Luma([(f64::from(sum) / f64::from(n * n)).round() as u8])
        });
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let pattern = match args.first().map(String::as_str) {
        Some("circles") => TargetPattern::Circles,
        _ => TargetPattern::Checker,
    };
    let only = args.get(1).cloned();
    let supersample: u32 = std::env::var("SUPERSAMPLE")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1);
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/chapter-cell.toml");
    let base = Scene::from_file(&path).unwrap();
    let mut renderer = Renderer::new().unwrap();
    for (name, turn_off) in variants() {
        if only.as_deref().is_some_and(|o| o != name) {
            continue;
        }
        let mut scene = base.clone();
        turn_off(&mut scene);
        let target = scene_target(&scene, pattern);
        let mut views = render_views(&mut renderer, &scene, 1, &target, 20, 7).unwrap();
        if supersample > 1 {
            supersampled(&mut renderer, &scene, &mut views, supersample);
        }
        let cam = CameraModel::at_zone(&scene, &scene.zones[0]);
        let (mut sum, mut max, mut n) = (0.0f64, 0.0f64, 0usize);
        // Error along each axis by eighths of the distortion's shift's fraction.
        let mut by_shift = [[(0.0f64, 0usize); 8]; 2];
        let mut found_all = Vec::new();
        for v in &views {
            let mut found = detect(&v.image, &target).unwrap();
            let t = &v.truth.points_px;
            let m = t.len();
            let off =
                |f: &[[f64; 2]], i: usize, j: usize| (f[i][0] - t[j][0]).hypot(f[i][1] - t[j][1]);
            // A dot grid is symmetric under a half turn.
            let straight: f64 = (0..m).map(|i| off(&found, i, i)).sum();
            let turned: f64 = (0..m).map(|i| off(&found, i, m - 1 - i)).sum();
            if turned < straight {
                found.reverse();
            }
            for i in 0..m {
                let e = off(&found, i, i);
                sum += e;
                max = max.max(e);
                n += 1;
                // The pinhole's point (OpenCV pixels) the distortion pass read it from.
                let c = [
                    cam.principal_point_px[0] - 0.5,
                    cam.principal_point_px[1] - 0.5,
                ];
                let f = cam.focal_px;
                let [u, w] = undistort(&cam.distortion, (t[i][0] - c[0]) / f, (t[i][1] - c[1]) / f);
                let src = [c[0] + f * u, c[1] + f * w];
                for a in 0..2 {
                    let shift = src[a] - t[i][a];
                    let bin = ((shift - shift.floor()) * 8.0) as usize % 8;
                    by_shift[a][bin].0 += found[i][a] - t[i][a];
                    by_shift[a][bin].1 += 1;
                }
            }
            found_all.push(found);
        }
        let e = calibrate(
            &found_all,
            &target,
            views[0].truth.camera.image_size_px,
            CalibrationOptions::default(),
        )
        .unwrap();
        let (g, s) = (e.intrinsics(), &e.std_errors);
        println!(
            "{name:>17}: error mean {:.4} max {:.4} px | fx {:.2}±{:.2} fy {:.2}±{:.2} \
             cx {:.2}±{:.2} cy {:.2}±{:.2} k1 {:.4}±{:.4} k2 {:.4}±{:.4} RMS {:.4} px",
            sum / n as f64,
            max,
            g[0],
            s[0],
            g[1],
            s[1],
            g[2],
            s[2],
            g[3],
            s[3],
            g[4],
            s[4],
            g[5],
            s[5],
            e.rms_px
        );
        for (a, axis) in ["x", "y"].iter().enumerate() {
            let cells: Vec<String> = by_shift[a]
                .iter()
                .map(|(s, k)| format!("{:+.3}", s / (*k).max(1) as f64))
                .collect();
            println!(
                "{:>17}  {axis} error by shift fraction /8: {}",
                "",
                cells.join(" ")
            );
        }
    }
}
