//! Camera calibration: 20 rendered views of each target through the chapter cell's lens,
//! against the renderer's camera and against OpenCV; bad input.

mod bad_input;
mod hand_eye;
mod opencv;
mod pnp;
mod rendered;
mod scene;
mod tilt;

use std::sync::OnceLock;
use twin::calibrate::target::{Target, TargetPattern};
use twin::calibrate::views::{TargetView, render_views, scene_target};
use twin::scene::Scene;

/// The views each target is calibrated from (20, as a calibration's usual set).
pub const VIEWS: usize = 20;

/// The chapter's cell: its lens distorts (`camera.distortion`) and its camera tilts.
pub fn chapter_scene() -> Scene {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/chapter-cell.toml");
    Scene::from_file(&path).unwrap()
}

/// The target and its 20 views in zone 1 of the chapter's cell, rendered once for every
/// test of the pattern.
pub fn views(pattern: TargetPattern) -> &'static (Target, Vec<TargetView>) {
    static CHECKER: OnceLock<(Target, Vec<TargetView>)> = OnceLock::new();
    static CIRCLES: OnceLock<(Target, Vec<TargetView>)> = OnceLock::new();
    let cell = match pattern {
        TargetPattern::Checker => &CHECKER,
        TargetPattern::Circles => &CIRCLES,
    };
    cell.get_or_init(|| {
        let scene = chapter_scene();
        let target = scene_target(&scene, pattern);
        let mut renderer = twin::render::Renderer::new().unwrap();
        let t0 = std::time::Instant::now();
        let v = render_views(&mut renderer, &scene, 1, &target, VIEWS, 7).unwrap();
        eprintln!(
            "rendered {VIEWS} {} views in {:.2} s",
            pattern.name(),
            t0.elapsed().as_secs_f64()
        );
        (target, v)
    })
}
