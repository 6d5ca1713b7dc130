//! Bad input gives a clear error naming its cause, never a panic: frames without a target,
//! fewer than 3 views, views all parallel, frames of any bytes.

use super::views;
use crate::util::{run, scratch};
use image::GrayImage;
use proptest::prelude::*;
use twin::calibrate::CalibrationError;
use twin::calibrate::detect::detect;
use twin::calibrate::target::{Target, TargetPattern, TargetPose, project_camera_point};
use twin::calibrate::zhang::{CalibrationOptions, calibrate};

#[test]
fn a_frame_without_a_target_is_named() {
    let t = Target::default_for(TargetPattern::Checker);
    let blank = GrayImage::from_pixel(640, 480, image::Luma([128]));
    let e = detect(&blank, &t).unwrap_err();
    assert!(matches!(e, CalibrationError::NoTarget { .. }), "{e}");
    // The cell's frame of pegs on the belt holds no target either.
    let (frame, _) = twin::cell::camera::render_zone(&super::chapter_scene(), 1, 3, 1.0).unwrap();
    for pattern in [TargetPattern::Checker, TargetPattern::Circles] {
        let e = detect(&frame, &Target::default_for(pattern)).unwrap_err();
        assert!(matches!(e, CalibrationError::NoTarget { .. }), "{e}");
    }
    // Through the command line, the file is named and the exit code is 2.
    let dir = scratch("calibrate-no-target");
    let path = dir.join("pegs.png");
    frame.save(&path).unwrap();
    let p = path.to_str().unwrap();
    let out = run(&[
        "calibrate",
        "camera",
        p,
        p,
        p,
        "--pattern",
        "checker",
        "--out",
        "/dev/null/x",
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("pegs.png") && err.contains("no checker target"),
        "{err}"
    );
    let bad = dir.join("not-a-frame.png");
    std::fs::write(&bad, b"not a png").unwrap();
    let out = run(&[
        "calibrate",
        "camera",
        bad.to_str().unwrap(),
        "--pattern",
        "circles",
        "--out",
        "x.toml",
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("not-a-frame.png"), "{err}");
}

#[test]
fn fewer_than_three_views_are_refused() {
    let (target, views) = views(TargetPattern::Checker);
    let found: Vec<Vec<[f64; 2]>> = views[..2]
        .iter()
        .map(|v| detect(&v.image, target).unwrap())
        .collect();
    let e = calibrate(&found, target, [640, 480], CalibrationOptions::default()).unwrap_err();
    assert!(
        matches!(e, CalibrationError::TooFewViews { views: 2 }),
        "{e}"
    );
    assert!(e.to_string().contains("at least 3"), "{e}");
    // Through the command line, with rendered frames.
    let dir = scratch("calibrate-two-views");
    let mut paths = Vec::new();
    for v in &views[..2] {
        let p = dir.join(format!("v{}.png", v.truth.view));
        v.image.save(&p).unwrap();
        paths.push(p.display().to_string());
    }
    let out = run(&[
        "calibrate",
        "camera",
        &paths[0],
        &paths[1],
        "--pattern",
        "checker",
        "--out",
        "c.toml",
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("at least 3"), "{err}");
}

#[test]
fn views_all_parallel_are_degenerate() {
    // The target lying flat on the belt in every view, moved and turned about its normal
    // only: its planes are parallel, which constrain the intrinsics as one view does.
    let t = Target::default_for(TargetPattern::Checker);
    let k = [-0.08, 0.05, 0.0003, -0.0002, 0.0];
    let views: Vec<Vec<[f64; 2]>> = (0..8)
        .map(|i| {
            let pose = TargetPose {
                rvec: [0.0, 0.0, 0.4 * i as f64],
                tvec_mm: [-40.0 + 5.0 * i as f64, -30.0 + 3.0 * i as f64, 500.0],
            };
            t.points_mm()
                .iter()
                .map(|p| {
                    let q = project_camera_point(
                        [1600.0, 1600.0, 319.5, 239.5],
                        &k,
                        pose.to_camera(*p),
                    )
                    .unwrap();
                    // A twentieth of a pixel of noise, as detection leaves.
                    let n =
                        ((i * 31 + p[0] as usize * 7 + p[1] as usize * 3) % 11) as f64 / 11.0 - 0.5;
                    [q[0] + 0.05 * n, q[1] - 0.05 * n]
                })
                .collect()
        })
        .collect();
    let e = calibrate(&views, &t, [640, 480], CalibrationOptions::default()).unwrap_err();
    assert!(matches!(e, CalibrationError::Degenerate { .. }), "{e}");
    assert!(e.to_string().contains("parallel"), "{e}");
}

#[test]
fn odd_frames_do_not_panic_the_detector() {
    let targets = [
        Target::default_for(TargetPattern::Checker),
        Target::default_for(TargetPattern::Circles),
    ];
    let fixed = [
        GrayImage::new(0, 0),
        GrayImage::new(1, 1),
        GrayImage::new(3, 5000),
        GrayImage::from_pixel(16, 16, image::Luma([255])),
        GrayImage::from_pixel(640, 480, image::Luma([0])),
        GrayImage::from_fn(640, 480, |x, y| {
            image::Luma([if (x / 7 + y / 7) % 2 == 0 { 0 } else { 255 }])
        }),
        GrayImage::from_fn(300, 200, |x, y| {
            image::Luma([if (x % 9 < 3) && (y % 9 < 3) { 0 } else { 255 }])
        }),
    ];
    for img in &fixed {
        for t in &targets {
            let _ = detect(img, t);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, .. ProptestConfig::default() })]

    #[test]
    fn random_frames_do_not_panic_the_detector(
        w in 0u32..120,
        h in 0u32..120,
        seed in any::<u64>(),
        checker in any::<bool>(),
    ) {
        let mut s = seed | 1;
        let img = GrayImage::from_fn(w, h, |_, _| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            image::Luma([(s >> 56) as u8])
        });
        let pattern = if checker { TargetPattern::Checker } else { TargetPattern::Circles };
        let r = detect(&img, &Target::default_for(pattern));
        if let Ok(points) = r {
            prop_assert_eq!(points.len(), Target::default_for(pattern).point_count());
        }
    }
}
