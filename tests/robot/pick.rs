//! Guards the pick from the running belt: from a vision pose with 1 mm of error, the robot
//! tracks the belt, grasps the peg and lifts it clear, and the measured grasp offset is
//! that error (seen from the gripper), not a silently corrected perfect grasp.

use glam::Vec3;
use twin::physics::World;
use twin::robot::pick::{VisionPose, pick};
use twin::scene::Scene;
use twin::shape::Class;

#[test]
fn a_peg_on_the_moving_belt_is_grasped_with_the_vision_error() {
    let scene = Scene::default();
    let mut world = World::new(&scene, 5).unwrap();
    world.settle(1.0).unwrap();
    world.set_belt_speed_mm_s(scene.conveyor.speed_mm_s.0);
    for _ in 0..300 {
        world.step();
    }
    let i = (0..world.peg_count())
        .find(|&i| world.peg_shape(i).unwrap().class == Class::Square)
        .unwrap();
    let (p, q) = world.peg_pose(i).unwrap();
    let x = q * Vec3::X;
    let yaw_deg = f64::from(x.y).atan2(f64::from(x.x)).to_degrees();
    // The vision system is 1 mm off, at 30 degrees to the belt.
    let err = [0.866, 0.5];
    let pose = VisionPose {
        centroid_mm: [f64::from(p.x) + err[0], f64::from(p.y) + err[1]],
        orientation_deg: yaw_deg,
        class: Class::Square,
    };
    let seen = world.time_s();
    let r = pick(&mut world, &scene, &pose, seen).unwrap();
    println!("{r:?}");
    // The gripper went to the reported pose, so the peg sits at -error in its frame.
    let (s, c) = yaw_deg.to_radians().sin_cos();
    let expect = [-(c * err[0] + s * err[1]), -(-s * err[0] + c * err[1])];
    for k in 0..2 {
        assert!(
            (r.grasp_offset_mm[k] - expect[k]).abs() < 0.1,
            "offset {:?} vs {expect:?}",
            r.grasp_offset_mm
        );
    }
    let measured = r.grasp_offset_mm[0].hypot(r.grasp_offset_mm[1]);
    assert!((measured - 1.0).abs() < 0.1, "{measured} mm");
    assert!(r.grasp_angle_deg.abs() < 0.5, "{}", r.grasp_angle_deg);
    assert!(r.lifted_mm > 55.0, "lifted {} mm", r.lifted_mm);
    assert!(r.time_s > 0.5 && r.time_s < 5.0, "{} s", r.time_s);
    assert!(r.max_body_speed_mm_s < twin::robot::MAX_BODY_SPEED_MM_S);
}

#[test]
fn a_pose_with_no_peg_under_it_is_an_error() {
    let scene = Scene::default();
    let mut world = World::new(&scene, 5).unwrap();
    world.settle(1.0).unwrap();
    let pose = VisionPose {
        centroid_mm: [300.0, -200.0],
        orientation_deg: 0.0,
        class: Class::Circle,
    };
    let t = world.time_s();
    assert!(pick(&mut world, &scene, &pose, t).is_err());
    let bad = VisionPose {
        centroid_mm: [f64::NAN, 0.0],
        ..pose
    };
    assert!(pick(&mut world, &scene, &bad, t).is_err());
}
