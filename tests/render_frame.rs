//! Guards against the renderer silently producing a wrong-sized, blank or saturated frame,
//! or failing to find an adapter on the lavapipe CI machine.

use twin::render::render_zone;
use twin::scene::Scene;

#[test]
fn both_zones_render_640x480_with_content() {
    let scene = Scene::default();
    for zone in [1, 2] {
        let (img, truth) = render_zone(&scene, zone, 7, 1.0).expect("render");
        assert_eq!(img.dimensions(), (640, 480));
        if let Ok(dir) = std::env::var("TWIN_DUMP") {
            img.save(format!("{dir}/zone{zone}.png")).unwrap();
            eprintln!("{truth:#?}");
        }
        let (lo, hi) = img.pixels().fold((255u8, 0u8), |(lo, hi), p| (lo.min(p[0]), hi.max(p[0])));
        assert!(hi == 255 && lo < 60, "zone {zone}: grey range {lo}..{hi}");
        assert!(!truth.parts.is_empty());
    }
}
