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
