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
