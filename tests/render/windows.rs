//! Frames drawn only in windows (the servo's first look at the LEDs): inside each window
//! every pixel is the whole frame's, outside them the frame is black. The cases are the
//! ones whose passes read furthest round a pixel: the halo of a saturated LED, the
//! chapter lens's distortion, and the smear of a running belt.

use glam::Vec3;
use image::GrayImage;
use twin::cell::camera::zone_snapshot;
use twin::render::{CameraModel, FrameWindow, Lighting, Renderer};
use twin::scene::Scene;
use twin::scene::snapshot::Snapshot;

fn chapter_cell() -> Scene {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/chapter-cell.toml");
    Scene::from_file(std::path::Path::new(path)).unwrap()
}

/// Renders `snapshot` whole and in `windows`, compares them pixel by pixel, and gives
/// both.
fn windowed(
    scene: &Scene,
    zone: usize,
    snapshot: &Snapshot,
    centres: &[[f64; 2]],
    seed: u64,
) -> (GrayImage, GrayImage) {
    let mut r = Renderer::new().unwrap();
    let cam = CameraModel::at_zone(scene, &scene.zones[zone - 1]);
    let size = (cam.width_px, cam.height_px);
    let windows: Vec<FrameWindow> = centres
        .iter()
        .filter_map(|&c| FrameWindow::around(c, 50, size))
        .collect();
    assert_eq!(windows.len(), centres.len(), "every window in view");
    let lighting = Lighting::draw(scene, seed, 1.0);
    let whole = r
        .render_from(scene, zone, &cam, snapshot, &lighting, seed)
        .unwrap();
    let part = r
        .render_windows_from(scene, zone, &cam, snapshot, &lighting, seed, Some(&windows))
        .unwrap();
    let mut inside = 0;
    for (x, y, p) in part.enumerate_pixels() {
        if windows.iter().any(|w| w.contains(x, y)) {
            inside += 1;
            assert_eq!(
                p.0[0],
                whole.get_pixel(x, y).0[0],
                "zone {zone}, seed {seed}: pixel ({x}, {y}) of a window differs from the whole frame's"
            );
        } else {
            assert_eq!(
                p.0[0], 0,
                "zone {zone}: pixel ({x}, {y}) outside the windows is drawn"
            );
        }
    }
    assert!(inside > 0);
    (whole, part)
}

/// Renders `snapshot` whole and in windows round `centres` (the LEDs), and compares them.
fn agrees(scene: &Scene, zone: usize, snapshot: &Snapshot, centres: &[[f64; 2]], seed: u64) {
    let (_, part) = windowed(scene, zone, snapshot, centres, seed);
    // The windows saw something: the LEDs saturate.
    assert!(
        part.as_raw().contains(&255),
        "zone {zone}: no LED in the windows"
    );
}

fn led_centres_px(scene: &Scene, zone: usize) -> Vec<[f64; 2]> {
    let z = &scene.zones[zone - 1];
    let cam = CameraModel::at_zone(scene, z);
    scene
        .led_centres_mm(z)
        .iter()
        .map(|&c| cam.project(c).unwrap())
        .collect()
}

#[test]
fn windows_round_the_leds_are_the_whole_frames_pixels() {
    for scene in [Scene::default(), chapter_cell()] {
        for zone in [1, 2] {
            let snapshot = zone_snapshot(&scene, zone, 3).unwrap();
            for seed in [1, 2] {
                agrees(&scene, zone, &snapshot, &led_centres_px(&scene, zone), seed);
            }
        }
    }
}

#[test]
fn windows_at_the_corners_of_a_distorting_frame_with_a_running_belt_are_exact() {
    // The lens shifts the corners most, and the smear reads furthest along x.
    let scene = chapter_cell();
    let mut snapshot = zone_snapshot(&scene, 1, 5).unwrap();
    snapshot.belt_speed_mm_s = 60.0;
    for b in &mut snapshot.bodies {
        b.velocity_mm_s = Vec3::new(60.0, 0.0, 0.0);
    }
    let mut centres = led_centres_px(&scene, 1);
    centres.extend([[20.0, 20.0], [630.0, 470.0], [320.0, 240.0]]);
    agrees(&scene, 1, &snapshot, &centres, 7);
}

/// The sensor pass draws tiles of 4 x 4 pixels and packs four pixels a word: a frame
/// whose width and height are not multiples of 4 ends in part of a tile. Its last column
/// and row are drawn like their neighbours (not left black, not written past), and windows
/// at its right and bottom edges are the whole frame's pixels.
#[test]
fn a_frame_not_a_whole_number_of_tiles_is_drawn_to_its_last_pixel() {
    let text = twin::scene::DEFAULT_SCENE_TOML
        .replace("width_px = 640", "width_px = 638")
        .replace("height_px = 480", "height_px = 477");
    let scene = Scene::from_toml_str(&text, "638 x 477").unwrap();
    let snapshot = zone_snapshot(&scene, 1, 3).unwrap();
    let (whole, _) = windowed(&scene, 1, &snapshot, &[[620.0, 460.0], [300.0, 470.0]], 2);
    assert_eq!(whole.dimensions(), (638, 477));
    let (w, h) = whole.dimensions();
    let mean_step = |a: &[(u32, u32)], b: &[(u32, u32)]| {
        let d: f64 = a
            .iter()
            .zip(b)
            .map(|(&(x, y), &(u, v))| {
                (f64::from(whole.get_pixel(x, y).0[0]) - f64::from(whole.get_pixel(u, v).0[0]))
                    .abs()
            })
            .sum();
        d / a.len() as f64
    };
    let column = |x: u32| (0..h).map(|y| (x, y)).collect::<Vec<_>>();
    let row = |y: u32| (0..w).map(|x| (x, y)).collect::<Vec<_>>();
    // Neighbouring columns and rows of a frame of the cell differ by a few grey levels
    // (the noise, sigma 1-2 levels, and edges); a column left black would differ by the
    // belt's or the table's level.
    for (step, what) in [
        (mean_step(&column(w - 1), &column(w - 2)), "last column"),
        (mean_step(&row(h - 1), &row(h - 2)), "last row"),
    ] {
        assert!(
            step < 6.0,
            "the {what} differs from its neighbour by {step:.1} grey levels on average"
        );
    }
    assert!(
        column(w - 1)
            .iter()
            .all(|&(x, y)| whole.get_pixel(x, y).0[0] > 0)
    );
}
