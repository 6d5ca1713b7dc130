//! Guards against the renderer silently producing a wrong-sized, blank or washed-out
//! frame, or failing to find an adapter (lavapipe, or GL as the fallback).

use twin::render::Renderer;
use twin::scene::Scene;

#[test]
fn both_zones_render_640x480_with_content() {
    let scene = Scene::default();
    let mut renderer = Renderer::new().expect("an adapter");
    eprintln!("adapter: {}", renderer.adapter_description());
    let seed = std::env::var("TWIN_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(7);
    for zone in [1, 2] {
        let (img, truth) =
            twin::cell::camera::render_zone_with(&mut renderer, &scene, zone, seed, 1.0)
                .expect("render");
        assert_eq!(img.dimensions(), (640, 480));
        if let Ok(dir) = std::env::var("TWIN_DUMP") {
            img.save(format!("{dir}/zone{zone}.png")).unwrap();
            eprintln!("{truth:#?}");
        }
        let (lo, hi) = img
            .pixels()
            .fold((255u8, 0u8), |(lo, hi), p| (lo.min(p[0]), hi.max(p[0])));
        assert!(hi == 255 && lo < 60, "zone {zone}: grey range {lo}..{hi}");
        assert!(!truth.parts.is_empty());
    }
}
