//! Regression: a peg whose top overlaps the bright side rail of the belt in the image was
//! missed. After the illumination is flattened the rail (grey, reaching both side borders)
//! lies above the pieces' level, so the peg and the rail were one blob, and that blob was
//! rejected as touching the border (2% of the parts of rendered dataset frames). The
//! frame here is drawn by the test itself, by supersampled coverage: a dark belt, a grey
//! rail along the bottom, bright squares half on the rail, two LEDs. With two pieces of
//! differing brightness on the rail, the cut at the valley below the brightest mode lost
//! the dimmer one; the cut is the valley above the rail's own mode.

use image::{GrayImage, Luma};
use twin::vision::{self, Calibration, RejectReason};

/// A square's centre (px), half side (px), turn of its sides (degrees) and grey level.
type Square = ([f64; 2], f64, f64, f64);
const BRIGHT: Square = ([300.0, 392.0], 40.0, 20.0, 200.0);
const DIMMER: Square = ([500.0, 400.0], 36.0, -10.0, 160.0);
/// The rail starts at this row.
const RAIL_Y: f64 = 416.0;

fn level_at(squares: &[Square], x: f64, y: f64) -> f64 {
    let led = |cx: f64| (x - cx).hypot(y - 438.0) < 4.8;
    if led(240.0) || led(400.0) {
        return 255.0;
    }
    for &(c, half, turn_deg, level) in squares {
        let (s, k) = turn_deg.to_radians().sin_cos();
        let (dx, dy) = (x - c[0], y - c[1]);
        let (u, v) = (k * dx + s * dy, -s * dx + k * dy);
        if u.abs() < half && v.abs() < half {
            return level;
        }
    }
    if y >= RAIL_Y { 100.0 } else { 50.0 }
}

fn frame(squares: &[Square]) -> GrayImage {
    let n = 4;
    GrayImage::from_fn(640, 480, |x, y| {
        let mut s = 0.0;
        for j in 0..n {
            for i in 0..n {
                let fx = x as f64 + (i as f64 + 0.5) / n as f64;
                let fy = y as f64 + (j as f64 + 0.5) / n as f64;
                s += level_at(squares, fx, fy);
            }
        }
        // A little fixed pattern noise, so that the histograms are not single bins.
        let noise = ((x * 7 + y * 13) % 5) as f64 - 2.0;
        Luma([(s / (n * n) as f64 + noise).round().clamp(0.0, 255.0) as u8])
    })
}

fn check(squares: &[Square]) {
    let rec = vision::recognize(&frame(squares), &Calibration::default());
    assert!(rec.zone.is_some(), "{:?}", rec.led_search);
    assert_eq!(rec.pieces.len(), squares.len(), "{rec:#?}");
    for &(c, half, _, level) in squares {
        let p = rec
            .pieces
            .iter()
            .min_by(|a, b| {
                let d =
                    |p: &vision::Piece| (p.centroid_px[0] - c[0]).hypot(p.centroid_px[1] - c[1]);
                d(a).total_cmp(&d(b))
            })
            .unwrap();
        let err = (p.centroid_px[0] - c[0]).hypot(p.centroid_px[1] - c[1]);
        assert!(
            err < 0.3,
            "level {level}: centroid {:?}, {err} px off",
            p.centroid_px
        );
        let area = (2.0 * half).powi(2);
        assert!(
            (p.area_px as f64 - area).abs() < 0.03 * area,
            "level {level}: area {} px",
            p.area_px
        );
        assert_eq!(p.class, twin::shape::Class::Square);
    }
    // The rail itself is left out as touching the border.
    assert!(
        rec.rejected
            .iter()
            .any(|r| r.reason == RejectReason::TouchesBorder && r.bbox_px[3] == 480),
        "{:?}",
        rec.rejected
    );
}

#[test]
fn a_square_half_on_the_rail_is_found_and_the_rail_is_rejected() {
    check(&[BRIGHT]);
}

#[test]
fn two_squares_of_differing_brightness_on_the_rail_are_both_found() {
    check(&[BRIGHT, DIMMER]);
}
