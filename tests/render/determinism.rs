//! Guards reproducibility: a frame is a pure function of (scene, zone, seed, light gain),
//! so the same seed must give a byte-identical frame and a different seed a different one.

use twin::cell::camera::render_zone;
use twin::render::Renderer;
use twin::scene::Scene;

#[test]
fn same_seed_gives_byte_identical_frames() {
    let scene = Scene::default();
    for zone in [1, 2] {
        let (a, ta) = render_zone(&scene, zone, 42, 1.0).unwrap();
        let (b, tb) = render_zone(&scene, zone, 42, 1.0).unwrap();
        assert_eq!(a.as_raw(), b.as_raw(), "zone {zone}");
        assert_eq!(ta, tb);
        // A second, separate device gives the same bytes too.
        let mut other = Renderer::new().unwrap();
        let (c, _) =
            twin::cell::camera::render_zone_with(&mut other, &scene, zone, 42, 1.0).unwrap();
        assert_eq!(a.as_raw(), c.as_raw(), "zone {zone}, second device");
        let (d, _) = render_zone(&scene, zone, 43, 1.0).unwrap();
        assert_ne!(a.as_raw(), d.as_raw(), "zone {zone}: the seed must matter");
    }
}
