//! Guards the physics settings that the cell depends on: pegs dropped on the belt come to
//! rest within 1 s of simulated time without penetrating more than 0.02 mm (the clearance
//! is 0.1 mm), and the conveyor hook carries a resting peg at the belt speed within 2%.

use twin::physics::World;
use twin::scene::Scene;

#[test]
fn pegs_settle_within_one_second_without_penetration() {
    let scene = Scene::default();
    for seed in 0..6 {
        let mut world = World::new(&scene, seed).unwrap();
        let t = world
            .settle(1.0)
            .unwrap_or_else(|e| panic!("seed {seed}: {e}"));
        assert!(t <= 1.0, "seed {seed}: {t} s");
        // Keep stepping a little: resting must stay resting.
        for _ in 0..100 {
            world.step();
        }
        let pen = world.max_penetration_mm();
        assert!(pen <= 0.02, "seed {seed}: penetration {pen} mm");
        for i in 0..world.peg_count() {
            let (p, q) = world.peg_pose(i).unwrap();
            let axis = q * glam::Vec3::Z;
            assert!(axis.z > 0.999, "seed {seed} peg {i} tipped: {axis:?}");
            let expect_z = world.belt_surface_z_mm() + scene.pegs.length_mm.0 / 2.0;
            assert!(
                (p.z as f64 - expect_z).abs() < 0.02,
                "seed {seed} peg {i} z {}",
                p.z
            );
        }
    }
}

#[test]
fn conveyor_carries_pegs_at_the_belt_speed() {
    let scene = Scene::default();
    let speed = scene.conveyor.speed_mm_s.0;
    let mut world = World::new(&scene, 5).unwrap();
    world.settle(1.0).unwrap();
    world.set_belt_speed_mm_s(speed);
    // Let the pegs pick up speed, then measure the mean speed over 0.5 s.
    for _ in 0..300 {
        world.step();
    }
    let start: Vec<_> = (0..world.peg_count())
        .map(|i| world.peg_pose(i).unwrap().0)
        .collect();
    let steps = 500;
    for _ in 0..steps {
        world.step();
    }
    let dt = steps as f64 * 1e-3;
    for (i, s) in start.iter().enumerate() {
        let p = world.peg_pose(i).unwrap().0;
        let v = (p.x - s.x) as f64 / dt;
        assert!(
            (v - speed).abs() <= 0.02 * speed,
            "peg {i}: {v} mm/s vs belt {speed}"
        );
        assert!(((p.y - s.y) as f64).abs() < 0.5, "peg {i} drifted sideways");
    }
}

#[test]
fn pegs_rest_on_the_floor_of_their_holes_without_penetration() {
    // Guards the convex decomposition of the female blocks: a hole that is closed, too
    // tight (less than the 0.1 mm clearance) or made of overlapping pieces pushes the peg
    // out, tilts it or penetrates it. The peg starts inside the hole, 1 mm above the floor:
    // free-fall insertions jam (as real ones do without compliance), which is not the point.
    use glam::{Quat, Vec3};
    let scene = Scene::default();
    let g = &scene.block_geometry;
    for block in &scene.blocks {
        let mut world = World::new(&scene, 0).unwrap();
        world.settle(1.0).unwrap();
        world.set_belt_speed_mm_s(0.0);
        let i = (0..world.peg_count())
            .find(|&i| world.peg_shape(i).unwrap().class == block.class)
            .unwrap();
        let centroid = world.peg_shape(i).unwrap().centroid_mm();
        let rot = Quat::from_rotation_z(block.yaw_deg.0.to_radians() as f32);
        let c = Vec3::new(
            block.centre_xy_mm[0].0 as f32,
            block.centre_xy_mm[1].0 as f32,
            0.0,
        ) + rot * Vec3::new(centroid[0] as f32, centroid[1] as f32, 0.0);
        let half = (scene.pegs.length_mm.0 / 2.0) as f32;
        let floor = (g.height_mm.0 - g.hole_depth_mm.0) as f32;
        world
            .place_peg(i, Vec3::new(c.x, c.y, floor + half + 1.0), rot)
            .unwrap();
        let mut deepest = 0.0f64;
        for k in 0..500 {
            world.step();
            // Past the landing (a 1 mm drop), contacts must stay within the tolerance.
            if k > 50 {
                deepest = deepest.max(world.max_penetration_mm());
            }
        }
        let (p, q) = world.peg_pose(i).unwrap();
        let what = format!("{} hole (chamfer {})", block.class, block.chamfer);
        assert!(
            (p.z - (floor + half)).abs() < 0.02,
            "{what}: peg at z {}",
            p.z
        );
        assert!(
            (p.truncate() - c.truncate()).length() < 0.1,
            "{what}: moved to {p:?}"
        );
        assert!((q * Vec3::Z).z > 0.9999, "{what}: tilted");
        assert!(deepest <= 0.02, "{what}: penetration {deepest} mm");
    }
}

/// A peg carried 80 mm by the belt to a stop, as a cycle's conveyor does: by stepping
/// throughout, or coasting ([`World::coast`]) while it rides steadily and stepping the
/// last 20 steps. Gives its pose at the stop (belt still running), its pose once settled,
/// and the steps stepped.
fn carried(seed: u64, coast: bool) -> (glam::Vec3, glam::Vec3, glam::Quat, usize) {
    use glam::{Quat, Vec3};
    let mut scene = Scene::default();
    scene.pegs.items.truncate(1);
    let mut world = World::new(&scene, seed).unwrap();
    let z = (scene.conveyor.height_mm.0 + scene.pegs.length_mm.0 / 2.0 + 0.5) as f32;
    let yaw = (seed as f32 * 37.0).to_radians();
    world
        .place_peg(0, Vec3::new(-100.0, -180.0, z), Quat::from_rotation_z(yaw))
        .unwrap();
    let stop_x = -20.0;
    let mut stepped = 0;
    while let Some(x) = world
        .peg_pose(0)
        .map(|(p, _)| f64::from(p.x))
        .filter(|&x| x < stop_x)
    {
        let ahead = world
            .steady_step_mm()
            .filter(|_| coast)
            .map_or(0, |r| ((stop_x - x) / f64::from(r[0].x)) as usize);
        if ahead > 20 {
            world.coast(ahead - 20);
        } else {
            world.step();
            stepped += 1;
        }
    }
    let at_stop = world.peg_pose(0).unwrap().0;
    world.set_belt_speed_mm_s(0.0);
    world.settle(1.0).unwrap();
    let (p, q) = world.peg_pose(0).unwrap();
    (at_stop, p, q, stepped)
}

/// Coasting stands in for the steps of a peg riding the belt: at its stop the coasted peg
/// is within 0.01 mm of the stepped one (measured over 180 cycles of the chapter's
/// protocol: at most 0.007 mm). The stop itself (the belt halting under a sliding peg)
/// turns a micrometre into up to 0.08 mm and 0.3 degrees whatever the cause: moving the
/// stepped peg's start by 0.001 mm does as much. So the settled poses are held to 0.1 mm
/// and 0.5 degrees, and the coast must have spared most of the steps.
#[test]
fn a_coasting_peg_stops_where_a_stepped_one_does() {
    for seed in [1u64, 2, 3] {
        let (stop_a, rest_a, q_a, steps_a) = carried(seed, false);
        let (stop_b, rest_b, q_b, steps_b) = carried(seed, true);
        let d_stop = (stop_a - stop_b).length();
        assert!(d_stop < 0.01, "seed {seed}: at the stop {d_stop} mm apart");
        let d_rest = (rest_a - rest_b).length();
        assert!(d_rest < 0.1, "seed {seed}: settled {d_rest} mm apart");
        let turn = q_a.angle_between(q_b).to_degrees();
        assert!(turn < 0.5, "seed {seed}: settled {turn} degrees apart");
        assert!(
            steps_b * 5 < steps_a,
            "seed {seed}: coasting stepped {steps_b} of {steps_a} steps"
        );
    }
}

/// A world with a joint in it (the gripper holding a peg) never coasts: its motion is not
/// the steady ride of the belt.
#[test]
fn a_world_with_a_joint_does_not_coast() {
    use rapier3d::prelude::*;
    let scene = Scene::default();
    let mut world = World::new(&scene, 5).unwrap();
    world.settle(1.0).unwrap();
    // The belt runs again after the settling: the pegs pick up its speed.
    for _ in 0..200 {
        world.step();
    }
    assert!(world.is_steady(), "pegs riding the belt are steady");
    let peg = world.peg_body(0).unwrap();
    let rapier = world.rapier_mut();
    let holder = rapier.insert_body(RigidBodyBuilder::kinematic_position_based());
    rapier.insert_impulse_joint(holder, peg, FixedJointBuilder::new());
    for _ in 0..60 {
        world.step();
    }
    assert!(!world.is_steady());
}
