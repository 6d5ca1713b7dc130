//! Guards the jaws of the pick (`GripperModel::Jaws`) against plane geometry, not against
//! the twin's own numbers: flat parallel jaws centre a round peg across them and keep its
//! offset along them; they turn a square onto its faces when its turn is below
//! `45° - atan(μ)` (the two corner contacts' diagonal outside the friction cones) and
//! jam it otherwise; they centre the radiused square's extent across them, which moves
//! its centroid by the shape's own centroid offset (`Shape::centroid_mm`). No body runs
//! away, the peg rises with the gripper, and the ideal model's pick is unchanged.

use glam::{Quat, Vec3};
use std::time::Instant;
use twin::physics::World;
use twin::robot::MAX_BODY_SPEED_MM_S;
use twin::robot::pick::{GripperModel, Jaws, PickReport, VisionPose, pick, pick_with};
use twin::scene::Scene;
use twin::shape::Class;

/// Where the picked peg stands on the belt (cell frame, mm) and its yaw, degrees.
const AT_MM: [f32; 2] = [-40.0, -200.0];
const PEG_YAW_DEG: f64 = 30.0;

/// A settled world with the running belt, the peg of `class` placed at [`AT_MM`] turned by
/// [`PEG_YAW_DEG`] and the other pegs far from it along the belt.
fn world_with(class: Class) -> (Scene, World, usize) {
    let scene = Scene::default();
    let mut world = World::new(&scene, 5).unwrap();
    world.settle(1.0).unwrap();
    let z = (scene.conveyor.height_mm.0 + scene.pegs.length_mm.0 / 2.0) as f32;
    let i = (0..world.peg_count())
        .find(|&i| world.peg_shape(i).unwrap().class == class)
        .unwrap();
    let mut far = [-260.0f32, 200.0].into_iter();
    for j in 0..world.peg_count() {
        let (at, yaw) = if j == i {
            (Vec3::new(AT_MM[0], AT_MM[1], z), PEG_YAW_DEG)
        } else {
            (Vec3::new(far.next().unwrap(), AT_MM[1], z), 0.0)
        };
        let q = Quat::from_rotation_z(yaw.to_radians() as f32);
        world.place_peg(j, at, q).unwrap();
    }
    world.set_belt_speed_mm_s(scene.conveyor.speed_mm_s.0);
    for _ in 0..200 {
        world.step();
    }
    (scene, world, i)
}

/// The yaw of a rotation about the vertical, degrees.
fn yaw_deg(q: Quat) -> f64 {
    let x = q * Vec3::X;
    f64::from(x.y).atan2(f64::from(x.x)).to_degrees()
}

/// Picks peg `i` with `model` from a vision pose off by `across_mm` along the jaws'
/// closing axis, `along_mm` along the jaws and `turn_deg` (the gripper turned by minus
/// that against the peg): the peg then starts at (-across, -along) and `turn_deg` in the
/// gripper frame.
fn pick_off(
    class: Class,
    model: &GripperModel,
    across_mm: f64,
    along_mm: f64,
    turn_deg: f64,
) -> PickReport {
    let (scene, mut world, i) = world_with(class);
    let (p, q) = world.peg_pose(i).unwrap();
    let yaw = yaw_deg(q) - turn_deg;
    let (s, c) = yaw.to_radians().sin_cos();
    let pose = VisionPose {
        centroid_mm: [
            f64::from(p.x) + c * across_mm - s * along_mm,
            f64::from(p.y) + s * across_mm + c * along_mm,
        ],
        orientation_deg: yaw,
        class,
    };
    let seen = world.time_s();
    let r = pick_with(&mut world, &scene, &pose, seen, model).unwrap();
    println!("{class} across {across_mm} along {along_mm} turn {turn_deg}: {r:?}");
    assert!(r.lifted_mm > 55.0, "lifted {} mm", r.lifted_mm);
    assert!(r.max_body_speed_mm_s < MAX_BODY_SPEED_MM_S, "{r:?}");
    if let Some(j) = &r.jaws {
        assert!(j.max_jaw_speed_mm_s < MAX_BODY_SPEED_MM_S, "{j:?}");
        // Soft contacts under the 150 N per jaw squeeze (deepest where a corner jams on a
        // pad): below the 0.1 mm clearance, no contact blown apart.
        assert!(j.peak_penetration_mm < 0.1, "{j:?}");
        let share = match model {
            GripperModel::Jaws(m) => m.grip_force_n / 2.0,
            GripperModel::Ideal => 0.0,
        };
        for f in j.squeeze_n {
            assert!(f > 0.9 * share && f < 1.1 * share, "{j:?}");
        }
    }
    r
}

fn jaws(pad_friction: f64) -> GripperModel {
    GripperModel::Jaws(Jaws {
        pad_friction,
        ..Jaws::default()
    })
}

/// The turn from the nearest face-flat pose, degrees.
fn off_flat_deg(angle_deg: f64) -> f64 {
    let a = angle_deg.rem_euclid(90.0);
    a.min(90.0 - a)
}

/// A square turned by less than `45° - atan(μ)` ends flat on the pads; tolerance 0.5 deg
/// (the pads' contact is soft: a face settles flat within the few hundredths of a mm it
/// sinks in).
#[test]
fn a_turned_square_is_squared_by_low_friction_jaws() {
    let mu = 0.3;
    let limit = 45.0 - f64::atan(mu).to_degrees();
    for turn in [5.0, -10.0, 20.0] {
        assert!(f64::abs(turn) < limit);
        let r = pick_off(Class::Square, &jaws(mu), 0.0, 0.0, turn);
        assert!(
            off_flat_deg(r.grasp_angle_deg) < 0.5,
            "turned {turn}: ends at {} deg",
            r.grasp_angle_deg
        );
        let j = r.jaws.clone().unwrap();
        assert!((j.turned_deg + turn).abs() < 0.5, "{j:?}");
        // Squared about its centre, between jaws in step: still centred.
        assert!(r.grasp_offset_mm[0].abs() < 0.1, "{r:?}");
    }
}

/// With the default aluminium-on-steel pads (μ 0.61: the limit is 13.6 deg) a square
/// turned by 5 or 10 deg is squared, one turned by 20 deg jams between two corners and is
/// held turned.
#[test]
fn default_jaws_square_small_turns_and_jam_past_the_friction_angle() {
    let model = GripperModel::Jaws(Jaws::default());
    let mu = Jaws::default().pad_friction;
    let limit = 45.0 - f64::atan(mu).to_degrees();
    assert!((limit - 13.6).abs() < 0.1, "{limit}");
    for turn in [5.0, 10.0] {
        let r = pick_off(Class::Square, &model, 0.0, 0.0, turn);
        assert!(off_flat_deg(r.grasp_angle_deg) < 0.5, "{r:?}");
    }
    let r = pick_off(Class::Square, &model, 0.0, 0.0, 20.0);
    assert!(
        off_flat_deg(r.grasp_angle_deg) > limit,
        "a 20 deg turn past the {limit:.1} deg limit was squared: {r:?}"
    );
}

/// A round peg 1.5 mm off across the jaws ends on their centre (0.1 mm); its offset of
/// 1 mm along them is kept.
#[test]
fn a_round_peg_is_centred_across_the_jaws_and_kept_along_them() {
    let r = pick_off(
        Class::Circle,
        &GripperModel::Jaws(Jaws::default()),
        1.5,
        1.0,
        0.0,
    );
    assert!(r.grasp_offset_mm[0].abs() < 0.1, "{r:?}");
    assert!((r.grasp_offset_mm[1] + 1.0).abs() < 0.1, "{r:?}");
    let j = r.jaws.clone().unwrap();
    assert!((j.moved_mm[0] - 1.5).abs() < 0.1, "{j:?}");
    // The ideal gripper keeps the whole offset.
    let ideal = pick_off(Class::Circle, &GripperModel::Ideal, 1.5, 1.0, 0.0);
    assert!((ideal.grasp_offset_mm[0] + 1.5).abs() < 0.1, "{ideal:?}");
}

/// Picked at no offset, the circle stays put, and so does the radiused square but for the
/// jaws centring its extent across them: its centroid ends where the shape's geometry
/// puts it relative to that extent's middle. Neither is turned.
#[test]
fn pegs_picked_on_centre_stay_put() {
    let model = GripperModel::Jaws(Jaws::default());
    let c = pick_off(Class::Circle, &model, 0.0, 0.0, 0.0);
    assert!(c.grasp_offset_mm[0].abs() < 0.1 && c.grasp_offset_mm[1].abs() < 0.1);
    let r = pick_off(Class::RadiusedSquare, &model, 0.0, 0.0, 0.0);
    let scene = Scene::default();
    let shape = scene
        .pegs
        .items
        .iter()
        .map(|p| p.shape())
        .find(|s| s.class == Class::RadiusedSquare)
        .unwrap();
    let g = shape.centroid_mm();
    let xs: Vec<f64> = shape.outline_mm(64).iter().map(|p| p[0]).collect();
    let mid = (xs.iter().cloned().fold(f64::MAX, f64::min)
        + xs.iter().cloned().fold(f64::MIN, f64::max))
        / 2.0;
    let expect_x = g[0] - mid;
    assert!(
        expect_x < -0.5,
        "the centroid lies {expect_x} mm off the middle"
    );
    assert!(
        (r.grasp_offset_mm[0] - expect_x).abs() < 0.1,
        "{r:?} vs {expect_x}"
    );
    assert!(r.grasp_offset_mm[1].abs() < 0.1, "{r:?}");
    assert!(r.grasp_angle_deg.abs() < 0.5, "{r:?}");
}

/// The ideal model is `pick` itself, and the jaws' extra cost in CPU time is measured
/// (printed; run in release for the figure).
#[test]
fn the_ideal_model_is_the_plain_pick_and_the_jaws_cost_is_timed() {
    let (scene, mut a, i) = world_with(Class::Square);
    let (_, mut b, _) = world_with(Class::Square);
    let (p, q) = a.peg_pose(i).unwrap();
    let pose = VisionPose {
        centroid_mm: [f64::from(p.x) + 0.5, f64::from(p.y)],
        orientation_deg: yaw_deg(q) + 3.0,
        class: Class::Square,
    };
    let t = a.time_s();
    let t0 = Instant::now();
    let plain = pick(&mut a, &scene, &pose, t).unwrap();
    let ideal_s = t0.elapsed().as_secs_f64();
    let with = pick_with(&mut b, &scene, &pose, t, &GripperModel::default()).unwrap();
    assert_eq!(plain, with);
    assert!(plain.jaws.is_none());
    let (_, mut c, _) = world_with(Class::Square);
    let t0 = Instant::now();
    let jawed = pick_with(
        &mut c,
        &scene,
        &pose,
        t,
        &GripperModel::Jaws(Jaws::default()),
    );
    let jaws_s = t0.elapsed().as_secs_f64();
    let jawed = jawed.unwrap();
    let (_, mut d, _) = world_with(Class::Square);
    let again = pick_with(
        &mut d,
        &scene,
        &pose,
        t,
        &GripperModel::Jaws(Jaws::default()),
    );
    assert_eq!(again.unwrap(), jawed, "the jaws' pick is deterministic");
    println!(
        "CPU time of one pick: ideal {:.1} ms, jaws {:.1} ms ({} s simulated, {} s with jaws)",
        ideal_s * 1e3,
        jaws_s * 1e3,
        plain.time_s,
        jawed.time_s
    );
}

/// Bad jaws are refused before anything moves.
#[test]
fn jaws_that_cannot_close_are_refused() {
    let (scene, mut world, i) = world_with(Class::Circle);
    let (p, _) = world.peg_pose(i).unwrap();
    let pose = VisionPose {
        centroid_mm: [f64::from(p.x), f64::from(p.y)],
        orientation_deg: 0.0,
        class: Class::Circle,
    };
    let t = world.time_s();
    for bad in [
        Jaws {
            stroke_per_jaw_mm: 30.0,
            ..Jaws::default()
        },
        Jaws {
            grip_force_n: f64::NAN,
            ..Jaws::default()
        },
        Jaws {
            pad_friction: -0.1,
            ..Jaws::default()
        },
    ] {
        let r = pick_with(&mut world, &scene, &pose, t, &GripperModel::Jaws(bad));
        assert!(r.is_err(), "{bad:?}");
    }
    assert_eq!(world.time_s(), t);
}

/// The turn from which the jaws no longer square the peg follows the friction angle: a
/// turn 2 deg below `45° - atan(μ)` is squared, one 1 deg above it jams, for pads of
/// μ 0.3 and 0.61; frictionless pads square even a turn of 44 deg.
#[test]
fn the_squaring_limit_is_the_friction_angle() {
    for mu in [0.3, 0.61] {
        let limit = 45.0 - f64::atan(mu).to_degrees();
        let below = pick_off(Class::Square, &jaws(mu), 0.0, 0.0, limit - 2.0);
        assert!(
            off_flat_deg(below.grasp_angle_deg) < 0.5,
            "mu {mu}: {below:?}"
        );
        let above = pick_off(Class::Square, &jaws(mu), 0.0, 0.0, limit + 1.0);
        assert!(
            (above.grasp_angle_deg - (limit + 1.0)).abs() < 1.0,
            "mu {mu}: {above:?}"
        );
    }
    let r = pick_off(Class::Square, &jaws(0.0), 0.0, 0.0, 44.0);
    assert!(off_flat_deg(r.grasp_angle_deg) < 0.5, "{r:?}");
}

/// The radiused square's rounded corner is a quarter circle about the peg's centre
/// (radius half the side, `Shape::corner_radius_mm`). Turned by `-a` it meets one jaw on
/// that arc, at the point on the closing axis, and the other at the opposite sharp
/// corner: a two-force body whose contacts' line lies
/// `atan((cos a - sin a) / (1 + cos a + sin a))` off the jaws' normal, 23.6 deg at
/// a = 5 deg. The jaws turn it flat only if that line lies outside the friction cones:
/// pads of μ 0.3 (16.7 deg) do, the default 0.61 (31.4 deg) hold it turned. Turned by
/// `+a` it meets both jaws at sharp corners and is squared as a square is (by the
/// default pads too: 40 deg against 31.4).
#[test]
fn a_radiused_square_on_its_rounded_corner_is_squared_only_outside_the_friction_cone() {
    let a = 5f64.to_radians();
    let line_deg = ((a.cos() - a.sin()) / (1.0 + a.cos() + a.sin()))
        .atan()
        .to_degrees();
    assert!((line_deg - 23.6).abs() < 0.05, "{line_deg}");
    let low = 0.3f64;
    assert!(low.atan().to_degrees() < line_deg);
    let r = pick_off(Class::RadiusedSquare, &jaws(low), 0.0, 0.0, -5.0);
    assert!(
        off_flat_deg(r.grasp_angle_deg) < 0.5,
        "mu {low} on the rounded corner: {r:?}"
    );
    let dry = Jaws::default().pad_friction;
    assert!(dry.atan().to_degrees() > line_deg);
    let model = GripperModel::Jaws(Jaws::default());
    let r = pick_off(Class::RadiusedSquare, &model, 0.0, 0.0, -5.0);
    assert!(
        (r.grasp_angle_deg + 5.0).abs() < 1.0,
        "mu {dry} on the rounded corner: {r:?}"
    );
    let r = pick_off(Class::RadiusedSquare, &model, 0.0, 0.0, 5.0);
    assert!(
        off_flat_deg(r.grasp_angle_deg) < 0.5,
        "mu {dry} on sharp corners: {r:?}"
    );
}
