//! Guards the camera sensor model: noise of the expected size (read + shot noise, drawn
//! per pixel from the seed) and vignetting that darkens the corners, so that a change to
//! the sensor pass cannot silently give noiseless or flat-field frames.

use crate::util;
use twin::cell::camera::render_zone;
use twin::scene::Scene;
use util::window_mean;

fn window_std(img: &image::GrayImage, x0: u32, y0: u32, n: u32) -> f64 {
    let v: Vec<f64> = (y0..y0 + n)
        .flat_map(|y| (x0..x0 + n).map(move |x| (x, y)))
        .map(|(x, y)| img.get_pixel(x, y)[0] as f64)
        .collect();
    let m = v.iter().sum::<f64>() / v.len() as f64;
    (v.iter().map(|a| (a - m).powi(2)).sum::<f64>() / v.len() as f64).sqrt()
}

#[test]
fn noise_has_the_modelled_size() {
    let scene = Scene::default();
    let (img, _) = render_zone(&scene, 1, 21, 1.0).unwrap();
    // The far rail at the top of the zone-1 view is a flat, evenly lit surface.
    let mean = window_mean(&img, 320.0, 30.0, 10);
    let s = &scene.sensor;
    let tone = mean / 255.0;
    let expect = (s.read_noise.0.powi(2) + s.shot_noise.0.powi(2) * tone).sqrt();
    let sigma = window_std(&img, 300, 20, 24);
    assert!(
        sigma > 0.7 * expect && sigma < 1.4 * expect + 0.3,
        "noise {sigma:.2} grey levels, modelled {expect:.2}"
    );
    // Without noise terms the same surface is flat (up to the vignetting gradient).
    let quiet = Scene::from_toml_str(
        &twin::scene::DEFAULT_SCENE_TOML
            .replace("read_noise = 1.0", "read_noise = 0.0")
            .replace("shot_noise = 2.0", "shot_noise = 0.0"),
        "quiet",
    )
    .unwrap();
    let (img, _) = render_zone(&quiet, 1, 21, 1.0).unwrap();
    assert!(window_std(&img, 300, 20, 24) < 0.6);
}

#[test]
fn vignetting_darkens_the_corners() {
    // The same frame with and without vignetting isolates it from the shading.
    let scene = Scene::default();
    let flat = Scene::from_toml_str(
        &twin::scene::DEFAULT_SCENE_TOML.replace("vignetting = 0.15", "vignetting = 0.0"),
        "flat",
    )
    .unwrap();
    let (img, _) = render_zone(&scene, 1, 21, 1.0).unwrap();
    let (ref_img, _) = render_zone(&flat, 1, 21, 1.0).unwrap();
    let at = |x: f64, y: f64| window_mean(&img, x, y, 8) / window_mean(&ref_img, x, y, 8);
    let (corner, centre) = (at(20.0, 30.0), at(320.0, 30.0));
    // 1 - 0.15 (r / r_corner)^2, then the 0.8 gamma: 0.90 at the corner, 0.97 mid-top.
    assert!((0.87..0.93).contains(&corner), "corner {corner:.3}");
    assert!((0.95..0.99).contains(&centre), "centre {centre:.3}");
}
