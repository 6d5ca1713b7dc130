//! Recognition on frames the project did not draw: the independent camera-frame
//! generator of `util::camera` (its own geometry, rasteriser, optics and sensor), normal
//! and hard sets at fixed seeds, held to the bounds of the robust-recognition work. The seeds of the two
//! bound tests were never looked at while tuning the pipeline; tuning used the seeds and
//! the per-phenomenon sets of `examples/camera_frames.rs` (`cargo run --release --example
//! camera_frames -- tuning|phenomena|dump DIR`).

use crate::util::camera::Look;
use crate::util::camera_figures::{Figures, max, mean, measure};

/// The robust-recognition bounds for one set.
struct Bounds {
    class: f64,
    centroid_mean_mm: f64,
    centroid_max_mm: f64,
    angle_mean_deg: f64,
    angle_max_deg: f64,
}

fn check(name: &str, f: &Figures, b: &Bounds) {
    eprintln!("{name}: {}", f.line());
    let found = f.parts - f.missed;
    assert!(
        f.with_leds as f64 >= 0.99 * f.frames as f64,
        "{name}: LED pair in {} of {} frames",
        f.with_leds,
        f.frames
    );
    assert!(
        f.missed as f64 <= 0.01 * f.parts as f64,
        "{name}: {} of {} parts missed",
        f.missed,
        f.parts
    );
    assert_eq!(f.spurious, 0, "{name}: spurious pieces");
    assert!(
        f.class_right as f64 >= b.class * found as f64,
        "{name}: class accuracy {}",
        f.class_right as f64 / found as f64
    );
    assert!(
        mean(&f.centroid_mm) <= b.centroid_mean_mm,
        "{name}: centroid mean"
    );
    assert!(
        max(&f.centroid_mm) <= b.centroid_max_mm,
        "{name}: centroid max"
    );
    assert!(mean(&f.angle_deg) <= b.angle_mean_deg, "{name}: angle mean");
    assert!(max(&f.angle_deg) <= b.angle_max_deg, "{name}: angle max");
}

#[test]
fn normal_camera_frames_meet_the_bounds() {
    let f = measure(&Look::normal(), 1..121);
    check(
        "normal",
        &f,
        &Bounds {
            class: 1.0,
            centroid_mean_mm: 0.05,
            centroid_max_mm: 0.2,
            angle_mean_deg: 0.3,
            angle_max_deg: 1.5,
        },
    );
}

#[test]
fn hard_camera_frames_meet_the_bounds() {
    let f = measure(&Look::hard(), 1001..1121);
    check(
        "hard",
        &f,
        &Bounds {
            class: 0.99,
            centroid_mean_mm: 0.1,
            centroid_max_mm: 1.0,
            angle_mean_deg: 1.0,
            angle_max_deg: 5.0,
        },
    );
    assert_eq!(f.cut_rejected, f.cut, "every cut part is rejected");
}
