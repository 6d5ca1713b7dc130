//! Guards the force-guided insertion: every peg goes into its chamfered hole from 2 mm
//! lateral errors (the corners of the range) and into its chamferless hole from 1 mm
//! (the spiral search), upright or tilted by 1 degree, in about the chapter's 140 motion
//! steps, without the physics cheating: contacts never overlap more than 0.05 mm, no
//! body moves faster than the documented bound, and the controller never pushes harder
//! than its force limit (plus a margin for one sensor cycle).

use twin::robot::{self, InsertRequest, MAX_BODY_SPEED_MM_S, insert::MAX_FORCE_N};
use twin::scene::Scene;
use twin::shape::Class;

fn check(class: Class, chamfer: bool, offset_mm: [f64; 2], tilt_deg: f64) -> String {
    let scene = Scene::default();
    let req = InsertRequest {
        shape: class,
        chamfer,
        offset_mm,
        angle_deg: 0.0,
        tilt_deg,
        seed: 7,
    };
    let r = robot::insert(&scene, &req).expect("the request is valid");
    let what = format!("{class} chamfer {chamfer} offset {offset_mm:?} tilt {tilt_deg}");
    assert!(r.success, "{what}: {:?}", r.reason);
    assert!(
        r.final_depth_mm >= 29.9,
        "{what}: depth {}",
        r.final_depth_mm
    );
    assert!(
        (140..=200).contains(&r.steps),
        "{what}: {} motion steps",
        r.steps
    );
    assert!(
        r.peak_penetration_mm <= 0.05,
        "{what}: penetration {} mm",
        r.peak_penetration_mm
    );
    assert!(
        r.max_body_speed_mm_s <= MAX_BODY_SPEED_MM_S,
        "{what}: {} mm/s",
        r.max_body_speed_mm_s
    );
    assert!(
        r.peak_force_n[2] <= MAX_FORCE_N + 2.0,
        "{what}: axial {} N",
        r.peak_force_n[2]
    );
    assert!(
        r.peak_joint_speed_ratio < 1.0,
        "{what}: joint speed over its limit"
    );
    assert!(
        r.ta_s > 1.0 && r.ta_s < robot::insert::TIME_CAP_S,
        "{what}: TA {}",
        r.ta_s
    );
    format!(
        "{what}: TA {:.2} s, {} steps, pen {:.4} mm, v {:.0} mm/s, F {:.1?} N",
        r.ta_s, r.steps, r.peak_penetration_mm, r.max_body_speed_mm_s, r.peak_force_n
    )
}

/// An upright `class` peg, held straight, `offset_mm` off its chamferless hole (seed 1).
fn chamferless(class: Class, offset_mm: [f64; 2]) -> InsertRequest {
    InsertRequest {
        shape: class,
        chamfer: false,
        offset_mm,
        angle_deg: 0.0,
        tilt_deg: 0.0,
        seed: 1,
    }
}

fn grid(class: Class) {
    let cases: [(bool, [f64; 2], f64); 6] = [
        (true, [2.0, 2.0], 0.0),
        (true, [-2.0, 2.0], 1.0),
        (true, [2.0, -2.0], 1.0),
        (false, [1.0, 1.0], 0.0),
        (false, [1.0, 0.0], 1.0),
        (false, [0.0, -1.0], 1.0),
    ];
    for (chamfer, offset, tilt) in cases {
        println!("{}", check(class, chamfer, offset, tilt));
    }
}

#[test]
fn circle_inserts_from_the_corners_of_the_error_range() {
    grid(Class::Circle);
}

#[test]
fn square_inserts_from_the_corners_of_the_error_range() {
    grid(Class::Square);
}

#[test]
fn radiused_square_inserts_from_the_corners_of_the_error_range() {
    grid(Class::RadiusedSquare);
}

#[test]
fn a_peg_sliding_off_the_chamfer_no_longer_catches_at_its_foot() {
    // The cause: the chamfer and the wall below it were two convex pieces, and the wall
    // piece's top face at the chamfer's foot lay inside the block's material. A radiused
    // square 0.85 mm off and turned by 0.6 degrees (cycle 4 of the chapter's cell) slid
    // down the chamfer, caught on that ledge, stalled and searched before it went in.
    // As one piece the chamfer leads it into the wall's line, in the chapter's 150 steps.
    let r = robot::insert(
        &Scene::default(),
        &InsertRequest {
            shape: Class::RadiusedSquare,
            chamfer: true,
            offset_mm: [-0.669, -0.514],
            angle_deg: -0.6,
            tilt_deg: 0.0,
            seed: 1,
        },
    )
    .expect("the request is valid");
    assert!(r.success, "{:?}", r.reason);
    assert!(!r.searched, "it searched ({} steps)", r.steps);
    assert!(r.steps <= 150, "{} steps", r.steps);
}

#[test]
fn the_spiral_no_longer_leaves_a_square_peg_that_tilted_into_one_axis_of_the_hole() {
    // The cause: a square peg off on both axes of its chamferless hole rests on an L of
    // the block's top and cannot dip; where the spiral carries it across one of the
    // hole's axes (within the half-clearance of it), it rests on one strip only and tilts
    // into the hole, its tip some 0.15 mm down, short of the 0.3 mm the search waited
    // for: the spiral ran on and the peg came back up onto the face. Now the first dip
    // starts the centring along that axis, and the peg stays down until it is in.
    let scene = Scene::default();
    let half_clearance = scene.block_geometry.clearance_mm.0 / 2.0;
    for offset_mm in [[1.0, -1.6], [1.5, 1.0]] {
        let r = robot::insert(&scene, &chamferless(Class::Square, offset_mm))
            .expect("the request is valid");
        assert!(r.success, "{offset_mm:?}: {:?}", r.reason);
        // The first dip after the peg has reached the face (its first 0.3 s: the tare
        // and the descent), and where the peg's tip stood then against the hole's axes.
        let z: Vec<f64> = r.trace.iter().map(|t| t.pos_mm[2]).collect();
        let start = r.trace.iter().position(|t| t.t_s > 0.3).unwrap();
        let first = (start..z.len())
            .find(|&i| z[i] < -0.1)
            .expect("the peg dips");
        let [x, y, _] = r.trace[first].pos_mm;
        assert!(
            x.abs().min(y.abs()) < half_clearance + 0.05,
            "{offset_mm:?}: dipped at ({x:.3}, {y:.3}) mm, off both axes"
        );
        let back = (first..z.len()).find(|&i| z[i] > -0.05);
        assert_eq!(
            back, None,
            "{offset_mm:?}: dipped at row {first}, back on the face at row {back:?}"
        );
    }
}

#[test]
fn the_wobble_finds_a_round_pegs_chamferless_hole_that_the_upright_spiral_crept_over() {
    // The cause: an upright round peg over its chamferless hole rests on the half ring of
    // the top face beyond the hole, whose chord passes within a fraction of a millimetre
    // of the peg's axis, so the search press hardly tilts it: it dips only within about
    // 0.2 mm of the hole's axis, and the 0.3 mm-pitch spiral crept 8-10 s (simulated)
    // over a 1.5 mm error. Tilted by the wobble, its lowest point drops over the hole's
    // edge on an arc of directions centred on the hole: the peg moves towards the hole
    // (against the drawn geometry: the hole's axis is the trace's origin) and is in
    // within 5 s from every direction of a 1.5 mm error.
    let scene = Scene::default();
    for k in 0..8 {
        let a = f64::from(k) * std::f64::consts::FRAC_PI_4;
        let offset_mm = [1.5 * a.cos(), 1.5 * a.sin()];
        let r = robot::insert(&scene, &chamferless(Class::Circle, offset_mm))
            .expect("the request is valid");
        assert!(r.success, "{offset_mm:?}: {:?}", r.reason);
        assert!(r.ta_s < 5.0, "{offset_mm:?}: TA {:.2} s", r.ta_s);
        // Where the tip first moved 0.5 mm from where it touched down: towards the axis.
        let [x0, y0, _] = r.trace[0].pos_mm;
        let moved = r
            .trace
            .iter()
            .find(|t| (t.pos_mm[0] - x0).hypot(t.pos_mm[1] - y0) > 0.5)
            .expect("the peg moves towards the hole");
        let (dx, dy) = (moved.pos_mm[0] - x0, moved.pos_mm[1] - y0);
        let cos = -(dx * x0 + dy * y0) / (dx.hypot(dy) * x0.hypot(y0));
        assert!(
            cos > 30f64.to_radians().cos(),
            "{offset_mm:?}: moved ({dx:.2}, {dy:.2}) mm, more than 30 deg off the hole"
        );
    }
}

#[test]
fn a_square_peg_off_mostly_along_one_axis_no_longer_sticks_to_the_wall_it_meets_first() {
    // The cause: a square's wobble tells only the quadrant of the hole (its lowest corner
    // dips alike for any direction within it), so the peg centres along the diagonal;
    // off by 0.34 mm along one axis and 1.45 mm along the other, it met the first wall
    // after half a millimetre, and the diagonal command pressed it on into that wall
    // until friction held it there: it fell back on the spiral (8.9 s simulated here, 76 s
    // on the chapter cell's clock). Now a wall that pushes back stops that axis alone.
    let scene = Scene::default();
    for class in [Class::Square, Class::RadiusedSquare] {
        for offset_mm in [[0.339, 1.45], [0.2, 1.8], [-1.6, 0.3]] {
            let r = robot::insert(&scene, &chamferless(class, offset_mm))
                .expect("the request is valid");
            assert!(r.success, "{class} {offset_mm:?}: {:?}", r.reason);
            assert!(r.ta_s < 5.0, "{class} {offset_mm:?}: TA {:.2} s", r.ta_s);
        }
    }
}
