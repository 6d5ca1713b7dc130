//! Guards the illumination invariants the vision stage relies on: the calibration LEDs
//! saturate (> 245) and the aluminium peg tops stay brighter than the belt, whether the
//! cell is dim, nominal or bright.

use crate::util;
use twin::cell::camera::render_zone;
use twin::render::PartKind;
use twin::scene::Scene;
use util::window_mean;

#[test]
fn leds_saturate_and_peg_tops_beat_the_belt_at_three_light_levels() {
    let scene = Scene::default();
    for gain in [0.4, 1.0, 1.6] {
        for zone in [1, 2] {
            let (img, truth) = render_zone(&scene, zone, 11, gain).unwrap();
            for led in truth.leds_px {
                let v = img.get_pixel(led[0] as u32, led[1] as u32)[0];
                assert!(v > 245, "zone {zone} gain {gain}: LED at {led:?} reads {v}");
                // The whole disc core, not just its centre pixel.
                assert!(window_mean(&img, led[0], led[1], 2) > 245.0, "gain {gain}");
            }
            if zone != 1 {
                continue;
            }
            // The free belt: the median of a strip between the pegs' band and the rail.
            let mut belt: Vec<u8> = (0..640)
                .flat_map(|x| (120..360).map(move |y| (x, y)))
                .map(|(x, y)| img.get_pixel(x, y)[0])
                .collect();
            belt.sort_unstable();
            let belt_median = belt[belt.len() / 2] as f64;
            for part in truth.parts.iter().filter(|p| p.kind == PartKind::Peg) {
                let top = window_mean(&img, part.centroid_px[0], part.centroid_px[1], 3);
                assert!(
                    top > belt_median + 40.0 * gain,
                    "gain {gain}: {} top {top} vs belt {belt_median}",
                    part.class
                );
            }
        }
    }
}
