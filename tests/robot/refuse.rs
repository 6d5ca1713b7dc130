//! Guards the controller's honesty when it cannot insert: a hole beyond the search's
//! capture range, or a peg beside the block, ends in a failure with a reason within the
//! time cap (never a claimed success); a radiused square turned by 90 degrees is refused
//! without being forced (shallow, within the force limit, no overlap); bad requests are
//! errors; and one seed always gives the same run.

use twin::robot::{self, InsertRequest, insert::MAX_FORCE_N, insert::TIME_CAP_S};
use twin::scene::Scene;
use twin::shape::Class;

fn req(shape: Class, chamfer: bool, offset_mm: [f64; 2], angle_deg: f64) -> InsertRequest {
    InsertRequest {
        shape,
        chamfer,
        offset_mm,
        angle_deg,
        tilt_deg: 0.0,
        seed: 3,
    }
}

#[test]
fn an_offset_beyond_the_capture_range_fails_within_the_time_cap() {
    let scene = Scene::default();
    let r = robot::insert(&scene, &req(Class::Square, false, [6.0, 0.0], 0.0)).unwrap();
    assert!(!r.success);
    let reason = r.reason.unwrap_or_default();
    assert!(reason.contains("no hole found"), "{reason}");
    assert!(r.ta_s <= TIME_CAP_S + 0.1, "{} s", r.ta_s);
    assert!(r.final_depth_mm < 0.5, "{}", r.final_depth_mm);
    assert!(r.peak_penetration_mm <= 0.05);
}

#[test]
fn a_peg_beside_the_block_is_a_miss_not_an_insertion() {
    let scene = Scene::default();
    let r = robot::insert(&scene, &req(Class::Square, true, [40.0, 0.0], 0.0)).unwrap();
    assert!(!r.success);
    let reason = r.reason.unwrap_or_default();
    assert!(reason.contains("missed the block"), "{reason}");
}

#[test]
fn a_radiused_square_turned_by_90_degrees_is_refused_not_forced() {
    let scene = Scene::default();
    for chamfer in [true, false] {
        let r = robot::insert(
            &scene,
            &req(Class::RadiusedSquare, chamfer, [0.0, 0.0], 90.0),
        )
        .unwrap();
        let what = format!("chamfer {chamfer}");
        assert!(!r.success, "{what}: inserted a peg that does not fit");
        let reason = r.reason.clone().unwrap_or_default();
        // Chamferless, the wobble's lowest corner dips into the hole's edge, and the peg
        // then does not drop in: "lost the hole", as honest a refusal.
        assert!(
            reason.contains("refused")
                || reason.contains("no hole found")
                || reason.contains("did not drop in"),
            "{what}: {reason}"
        );
        // It never got past the chamfer into the straight hole.
        let mouth = if chamfer { 5.0 } else { 0.0 };
        assert!(
            r.final_depth_mm < mouth + 1.0,
            "{what}: depth {}",
            r.final_depth_mm
        );
        assert!(
            r.peak_force_n[2] <= MAX_FORCE_N + 2.0,
            "{what}: {:?}",
            r.peak_force_n
        );
        assert!(
            r.peak_penetration_mm <= 0.05,
            "{what}: {}",
            r.peak_penetration_mm
        );
        assert!(r.max_body_speed_mm_s <= robot::MAX_BODY_SPEED_MM_S);
    }
}

#[test]
fn bad_requests_are_errors_with_context() {
    let scene = Scene::default();
    let mut r = req(Class::Circle, true, [f64::NAN, 0.0], 0.0);
    let e = robot::insert(&scene, &r).unwrap_err().to_string();
    assert!(e.contains("offset_mm[0]"), "{e}");
    r.offset_mm = [0.0, 0.0];
    r.tilt_deg = 30.0;
    let e = robot::insert(&scene, &r).unwrap_err().to_string();
    assert!(e.contains("tilt"), "{e}");
    let mut no_blocks = scene.clone();
    no_blocks.blocks.retain(|b| b.class != Class::Circle);
    let e = robot::insert(&no_blocks, &req(Class::Circle, true, [0.0; 2], 0.0))
        .unwrap_err()
        .to_string();
    assert!(e.contains("no circle block"), "{e}");
}

#[test]
fn one_seed_gives_one_run() {
    let scene = Scene::default();
    // The round hole has contacts of its own making (`physics::round_hole`): it too.
    for class in [Class::Circle, Class::RadiusedSquare] {
        let a = robot::insert(&scene, &req(class, true, [1.5, -1.0], 0.0)).unwrap();
        let b = robot::insert(&scene, &req(class, true, [1.5, -1.0], 0.0)).unwrap();
        assert_eq!(a, b, "{class}");
    }
    let a = robot::insert(&scene, &req(Class::Square, true, [1.5, -1.0], 0.0)).unwrap();
    let b = robot::insert(&scene, &req(Class::Square, true, [1.5, -1.0], 0.0)).unwrap();
    assert_eq!(a, b);
    let mut other = req(Class::Square, true, [1.5, -1.0], 0.0);
    other.seed = 4;
    let c = robot::insert(&scene, &other).unwrap();
    assert_ne!(a.trace, c.trace, "the seed must drive the sensor noise");
    assert!(a.success && c.success);
}

#[test]
fn the_trace_serialises_to_csv() {
    let scene = Scene::default();
    let r = robot::insert(&scene, &req(Class::Square, true, [0.0, 0.0], 0.0)).unwrap();
    let csv = robot::trace_csv(&r.trace);
    let mut lines = csv.lines();
    assert_eq!(
        lines.next(),
        Some("t_s,x_mm,y_mm,z_mm,fx_n,fy_n,fz_n,tx_nmm,ty_nmm,tz_nmm")
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), r.trace.len());
    assert!(rows.iter().all(|r| r.len() == 10));
    let last = rows.last().unwrap();
    assert!((last[3] + r.final_depth_mm).abs() < 0.01, "{last:?}");
    assert!(rows.windows(2).all(|w| w[1][0] > w[0][0]));
}
