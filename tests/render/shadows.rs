//! Guards the key light's shadow map: next to each part, on the side away from the key
//! light, the frame must be darker than the free surface (a broken shadow pass, a light
//! matrix pointing the wrong way or acne all fail it).

use crate::util;
use twin::cell::camera::render_zone;
use twin::render::PartKind;
use twin::scene::Scene;
use util::window_mean;

#[test]
fn parts_cast_shadows_away_from_the_key_light() {
    let scene = Scene::default();
    let az = scene.lights.key.azimuth_deg.0.to_radians();
    // Away from the light, in the image (image y is world -y).
    let away = [-az.cos(), az.sin()];
    for zone in [1, 2] {
        let (img, truth) = render_zone(&scene, zone, 3, 1.0).unwrap();
        let s = truth.scale_px_per_mm;
        let free = if zone == 1 {
            let mut belt: Vec<u8> = (0..640)
                .flat_map(|x| (120..360).map(move |y| (x, y)))
                .map(|(x, y)| img.get_pixel(x, y)[0])
                .collect();
            belt.sort_unstable();
            belt[belt.len() / 2] as f64
        } else {
            // The table's bottom-left corner: on the lit side of every block.
            window_mean(&img, 30.0, 455.0, 8)
        };
        let mut checked = 0;
        for part in &truth.parts {
            // Zone 2: only the front row, whose shadows fall on free table.
            if part.kind == PartKind::Hole && part.centroid_px[1] < 240.0 {
                continue;
            }
            let reach_mm = match part.kind {
                PartKind::Peg => part.silhouette_size_mm / 2.0 + 8.0,
                // Past the block's corner (half-diagonal of the 46 mm block).
                PartKind::Hole => scene.block_geometry.side_mm.0 / 2.0 * 1.42 + 5.0,
            };
            // Start from the part's footprint on the surface, not its (nearer) top.
            let a = truth.leds_px[0];
            let ex = [
                (truth.leds_px[1][0] - a[0]) / (50.0 * s),
                (truth.leds_px[1][1] - a[1]) / (50.0 * s),
            ];
            let c = part.centroid_mm;
            let base = [
                a[0] + s * (c[0] * ex[0] - c[1] * ex[1]),
                a[1] + s * (c[0] * ex[1] + c[1] * ex[0]),
            ];
            let p = [
                base[0] + away[0] * reach_mm * s,
                base[1] + away[1] * reach_mm * s,
            ];
            let shade = window_mean(&img, p[0], p[1], 2);
            assert!(
                shade < free - 10.0,
                "zone {zone} {} at {:?}: shadow side {shade} vs free {free}",
                part.class,
                part.centroid_px
            );
            checked += 1;
        }
        assert!(checked >= 3, "zone {zone}: only {checked} parts checked");
    }
}
