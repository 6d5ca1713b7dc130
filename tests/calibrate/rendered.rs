//! 20 rendered views of each target, with the chapter cell's lens: what the detector finds
//! against the exact projections, and what the calibration recovers against the camera
//! the renderer used.

use super::views;
use twin::calibrate::detect::detect;
use twin::calibrate::target::TargetPattern;
use twin::calibrate::zhang::{CalibrationOptions, INTRINSIC_NAMES, calibrate};
use twin::render::camera::undistort;

/// The detected points against the exact ones: (mean, largest) distance, px, over every
/// point of every view (the detector's order checked to be the target's, up to the
/// half turn that a symmetric target allows).
fn detection_errors(pattern: TargetPattern) -> (f64, f64, Vec<Vec<[f64; 2]>>) {
    let (target, views) = views(pattern);
    let (mut sum, mut max, mut n) = (0.0f64, 0.0f64, 0usize);
    let mut all = Vec::new();
    for v in views {
        let found =
            detect(&v.image, target).unwrap_or_else(|e| panic!("view {}: {e}", v.truth.view));
        let truth = &v.truth.points_px;
        let d = |a: &[[f64; 2]], flip: bool| -> Vec<f64> {
            let n = a.len();
            (0..n)
                .map(|i| {
                    let t = truth[if flip { n - 1 - i } else { i }];
                    (a[i][0] - t[0]).hypot(a[i][1] - t[1])
                })
                .collect()
        };
        let straight = d(&found, false);
        let errs = if straight.iter().cloned().fold(0.0, f64::max) < 2.0 {
            straight
        } else {
            // A dot grid is symmetric under a half turn: the detector starts at the end
            // nearer the image's top left, the truth at the target's first dot.
            assert_eq!(pattern, TargetPattern::Circles, "view {}", v.truth.view);
            d(&found, true)
        };
        for e in errs {
            sum += e;
            max = max.max(e);
            n += 1;
        }
        all.push(found);
    }
    (sum / n as f64, max, all)
}

/// What one target's views must give beyond the marks (focal length within 0.5 %,
/// principal point within 1 px, k1 and k2 within 2 % or 2 standard errors, RMS under
/// 0.1 px): the detection error's mean and largest, and the RMS, px.
struct Bounds {
    mean_px: f64,
    max_px: f64,
    rms_px: f64,
}

fn recovers_the_lens(pattern: TargetPattern, bounds: Bounds) {
    let (mean, max, found) = detection_errors(pattern);
    eprintln!(
        "{}: detection error mean {mean:.4} px, max {max:.4} px",
        pattern.name()
    );
    assert!(mean < bounds.mean_px && max < bounds.max_px, "{mean} {max}");
    let (target, views) = views(pattern);
    let cam = views[0].truth.camera;
    let e = calibrate(
        &found,
        target,
        cam.image_size_px,
        CalibrationOptions::default(),
    )
    .unwrap();
    let truth = cam.intrinsics();
    let got = e.intrinsics();
    for i in 0..8 {
        eprintln!(
            "{} {:>2}: {:>12.6e} +/- {:.2e} (renderer {:>12.6e})",
            pattern.name(),
            INTRINSIC_NAMES[i],
            got[i],
            e.std_errors[i],
            truth[i]
        );
    }
    eprintln!("{}: RMS {:.4} px", pattern.name(), e.rms_px);
    assert!(
        e.rms_px < 0.1 && e.rms_px < bounds.rms_px,
        "RMS {} px",
        e.rms_px
    );
    for i in 0..2 {
        assert!(
            (got[i] / truth[i] - 1.0).abs() < 0.005,
            "{}: {}",
            INTRINSIC_NAMES[i],
            got[i]
        );
    }
    for i in 2..4 {
        assert!(
            (got[i] - truth[i]).abs() < 1.0,
            "{}: {}",
            INTRINSIC_NAMES[i],
            got[i]
        );
    }
    for i in 4..6 {
        let tol = (0.02 * truth[i].abs()).max(2.0 * e.std_errors[i]);
        assert!(
            (got[i] - truth[i]).abs() <= tol,
            "{}: {} against {} (tolerance {tol})",
            INTRINSIC_NAMES[i],
            got[i],
            truth[i]
        );
    }
}

// Before the renderer drew the print as each pixel's exact share and the distortion pass
// applied the lens's blur at the exact point (it read the pinhole image bilinearly), the
// corners came out 0.086 px off on average and k2 was -0.43 for 0.05; measured: 0.026 px,
// k2 0.066 +/- 0.044 (docs/calibration.md).
#[test]
fn twenty_checker_views_recover_the_chapter_lens() {
    recovers_the_lens(
        TargetPattern::Checker,
        Bounds {
            mean_px: 0.04,
            max_px: 0.12,
            rms_px: 0.04,
        },
    );
}

// A dot's centroid is not the image of its centre under perspective (by up to 0.08 px
// here), but the offset follows the view's pose, so the fit takes it in: RMS 0.006 px.
#[test]
fn twenty_dot_grid_views_recover_the_chapter_lens() {
    recovers_the_lens(
        TargetPattern::Circles,
        Bounds {
            mean_px: 0.05,
            max_px: 0.12,
            rms_px: 0.015,
        },
    );
}

// The distortion pass's resampling once moved each corner by a sine of the fraction of a
// pixel it shifted it by (+0.023 px at an eighth to three eighths, -0.027 px at five to
// seven eighths, each axis), coherently over a ring of the frame. Now no eighth with 40
// corners or more is off by over 0.01 px on average.
#[test]
fn checker_corners_do_not_follow_the_distortion_shifts_fraction() {
    let (target, views) = views(TargetPattern::Checker);
    let cam = views[0].truth.camera;
    let mut bins = [[(0.0f64, 0usize); 8]; 2];
    for v in views {
        let found = detect(&v.image, target).unwrap();
        for (got, want) in found.iter().zip(&v.truth.points_px) {
            let [u, w] = undistort(
                &[cam.k[0], cam.k[1], cam.k[2], cam.k[3]],
                (want[0] - cam.cx_px) / cam.fx_px,
                (want[1] - cam.cy_px) / cam.fy_px,
            );
            let source = [cam.cx_px + cam.fx_px * u, cam.cy_px + cam.fy_px * w];
            for a in 0..2 {
                let shift = source[a] - want[a];
                let bin = ((shift - shift.floor()) * 8.0) as usize % 8;
                bins[a][bin].0 += got[a] - want[a];
                bins[a][bin].1 += 1;
            }
        }
    }
    for (a, axis) in bins.iter().enumerate() {
        for (b, (sum, n)) in axis.iter().enumerate() {
            if *n >= 40 {
                let mean = sum / *n as f64;
                assert!(
                    mean.abs() < 0.01,
                    "axis {a}, shift fraction {b}/8: {mean:+.4} px over {n} corners"
                );
            }
        }
    }
}
