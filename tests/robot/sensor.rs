//! Guards the wrist sensor's force balance: a peg held still in free air reads its own
//! weight within 1% (the sensor model: contacts + weight - inertia, with noise), and a
//! released peg resting on its hole floor is carried by contact forces summing to its
//! weight within 1% (the solver-impulse extraction, substeps and signs included).

use glam::{Quat, Vec3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rapier3d::prelude::Pose;
use twin::physics::GRAVITY_MM_S2;
use twin::robot::cell::AssemblyCell;
use twin::robot::sensor::{ForceSensor, contact_wrench_mn};
use twin::scene::Scene;
use twin::shape::Class;

fn cell(class: Class, tip_above_floor_mm: f32) -> AssemblyCell {
    let scene = Scene::default();
    let block = scene
        .blocks
        .iter()
        .find(|b| b.class == class && b.chamfer)
        .unwrap();
    let shape = scene
        .pegs
        .items
        .iter()
        .find(|p| p.class == class)
        .unwrap()
        .shape();
    let probe = AssemblyCell::new(&scene, block, shape, Pose::IDENTITY, Quat::IDENTITY).unwrap();
    let h = probe.hole;
    let at = h.to_world(Vec3::new(
        0.0,
        0.0,
        -(h.depth_mm as f32) + tip_above_floor_mm,
    ));
    AssemblyCell::new(
        &scene,
        block,
        shape,
        Pose::from_parts(at, h.rotation),
        Quat::IDENTITY,
    )
    .unwrap()
}

#[test]
fn a_held_peg_reads_its_weight() {
    for class in Class::ALL {
        // Held 40 mm above the floor, 10 mm above the block top: nothing touches.
        let mut c = cell(class, 40.0);
        let hold = *c.world.bodies.get(c.gripper).unwrap().position();
        for _ in 0..300 {
            c.step(hold);
        }
        let weight_n = c.peg_mass_kg * f64::from(GRAVITY_MM_S2) * 1e-3;
        let sensor_at = c.peg_tip_mm();
        let mut exact = ForceSensor::new(ChaCha8Rng::seed_from_u64(1), 0.0);
        let w = exact.read(&c.world, c.peg, sensor_at, Vec3::ZERO);
        let err = (-w.force_n[2] - weight_n).abs() / weight_n;
        assert!(err < 0.01, "{class}: {:?} vs {weight_n} N", w.force_n);
        // With noise, the mean of 400 readings (sigma 0.02 N each) stays within 1%.
        let mut noisy = ForceSensor::new(ChaCha8Rng::seed_from_u64(2), 1.0);
        let mean = (0..400)
            .map(|_| -noisy.read(&c.world, c.peg, sensor_at, Vec3::ZERO).force_n[2])
            .sum::<f64>()
            / 400.0;
        let err = (mean - weight_n).abs() / weight_n;
        println!(
            "{class}: weight {weight_n:.4} N, noisy mean {mean:.4} N ({:.2}%)",
            err * 100.0
        );
        assert!(err < 0.01, "{class}: noisy mean {mean} vs {weight_n} N");
    }
}

#[test]
fn a_resting_peg_is_carried_by_contacts_equal_to_its_weight() {
    for class in Class::ALL {
        let mut c = cell(class, 0.3);
        let hold = *c.world.bodies.get(c.gripper).unwrap().position();
        c.release();
        for _ in 0..500 {
            c.step(hold);
        }
        let (f, _) = contact_wrench_mn(&c.world, c.peg, c.peg_tip_mm());
        let weight_mn = c.peg_mass_kg * f64::from(GRAVITY_MM_S2);
        let err = (f64::from(f.z) - weight_mn).abs() / weight_mn;
        println!(
            "{class}: contact {f:?} mN vs weight {weight_mn:.2} mN ({:.3}%)",
            err * 100.0
        );
        assert!(err < 0.01, "{class}: {f:?} vs {weight_mn}");
        assert!(
            f.truncate().length() < 0.01 * weight_mn as f32,
            "{class}: lateral {f:?}"
        );
        assert!(c.max_penetration_mm() <= 0.05);
    }
}
