//! Regression: a peg whose top overlaps the bright side rail of the belt in the image was
//! missed. After the illumination is flattened the rail (grey, reaching both side borders)
//! lies above the pieces' level, so the peg and the rail were one blob, and that blob was
//! rejected as touching the border (2% of the parts of rendered dataset frames). The
//! frame here is drawn by the test itself, by supersampled coverage: a dark belt, a grey
//! rail along the bottom, a bright square half on the rail, two LEDs.

use image::{GrayImage, Luma};
use twin::vision::{self, Calibration, RejectReason};

/// The square's centre and half side, px; its sides turned by `TURN_DEG`.
const CENTRE: [f64; 2] = [300.0, 392.0];
const HALF_SIDE: f64 = 40.0;
const TURN_DEG: f64 = 20.0;
/// The rail starts at this row.
const RAIL_Y: f64 = 416.0;

fn level_at(x: f64, y: f64) -> f64 {
    let (s, c) = TURN_DEG.to_radians().sin_cos();
    let (dx, dy) = (x - CENTRE[0], y - CENTRE[1]);
    let (u, v) = (c * dx + s * dy, -s * dx + c * dy);
    let led = |cx: f64| (x - cx).hypot(y - 438.0) < 4.8;
    if led(240.0) || led(400.0) {
        255.0
    } else if u.abs() < HALF_SIDE && v.abs() < HALF_SIDE {
        200.0
    } else if y >= RAIL_Y {
        100.0
    } else {
        50.0
    }
}

fn frame() -> GrayImage {
    let n = 4;
    GrayImage::from_fn(640, 480, |x, y| {
        let mut s = 0.0;
        for j in 0..n {
            for i in 0..n {
                let fx = x as f64 + (i as f64 + 0.5) / n as f64;
                let fy = y as f64 + (j as f64 + 0.5) / n as f64;
                s += level_at(fx, fy);
            }
        }
        // A little fixed pattern noise, so that the histograms are not single bins.
        let noise = ((x * 7 + y * 13) % 5) as f64 - 2.0;
        Luma([(s / (n * n) as f64 + noise).round().clamp(0.0, 255.0) as u8])
    })
}

#[test]
fn a_square_half_on_the_rail_is_found_and_the_rail_is_rejected() {
    let rec = vision::recognize(&frame(), &Calibration::default());
    assert!(rec.zone.is_some(), "{:?}", rec.led_search);
    assert_eq!(rec.pieces.len(), 1, "{rec:#?}");
    let p = &rec.pieces[0];
    let err = (p.centroid_px[0] - CENTRE[0]).hypot(p.centroid_px[1] - CENTRE[1]);
    assert!(err < 0.3, "centroid {:?}, {err} px off", p.centroid_px);
    let area = (2.0 * HALF_SIDE).powi(2);
    assert!(
        (p.area_px as f64 - area).abs() < 0.03 * area,
        "area {} px",
        p.area_px
    );
    assert_eq!(p.class, twin::shape::Class::Square);
    // The rail itself is left out as touching the border.
    assert!(
        rec.rejected
            .iter()
            .any(|r| r.reason == RejectReason::TouchesBorder && r.bbox_px[3] == 480),
        "{:?}",
        rec.rejected
    );
}
