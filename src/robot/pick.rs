//! Picking a peg off the running belt from the pose the vision system reported.
//!
//! The robot knows the pose (centroid, orientation, class) at the time of the image and
//! the belt speed, so it predicts where the peg will be and tracks the belt (conveyor
//! tracking): a joint move to 60 mm above the predicted grasp, a straight descent, the
//! gripper's closing time, and a straight lift, all timed with the arm's motion
//! profiles. The gripper body follows the prediction in the cell's physics world; when
//! the fingers close, the peg is held where it really is relative to the fingers, and
//! that grasp offset is measured and reported (the insertion must live with it).
//!
//! Simplification: the fingers are not simulated as colliders. A real parallel gripper
//! would centre the peg along its closing axis; here the peg keeps its full offset, the
//! worst case for the insertion that follows.

use super::arm::{self, LinMove, PtpMove, Transform};
use super::error::{During, Result, RobotError};
use super::{APPROACH_MM, GRIPPER_S};
use crate::physics::World;
use crate::scene::Scene;
use crate::shape::Class;
use glam::{Quat, Vec3};
use rapier3d::prelude::*;

/// A peg's pose in zone 1 as the vision system reports it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VisionPose {
    /// Centroid on the belt, mm (cell frame).
    pub centroid_mm: [f64; 2],
    /// Orientation about the vertical, degrees.
    pub orientation_deg: f64,
    /// The recognised class.
    pub class: Class,
}

/// The outcome of a pick.
#[derive(Clone, Debug, PartialEq)]
pub struct PickReport {
    /// The peg's centroid relative to the fingers' centre, in the gripper frame (x, y
    /// across the fingers, z up), mm: the grasp offset the insertion must live with.
    pub grasp_offset_mm: [f64; 3],
    /// The peg's turn relative to the gripper about the vertical, degrees.
    pub grasp_angle_deg: f64,
    /// Simulated time from the start of the pick to the end of the lift, s.
    pub time_s: f64,
    /// How far the peg rose with the gripper, mm.
    pub lifted_mm: f64,
    /// Fastest peg speed during the pick, mm/s.
    pub max_body_speed_mm_s: f64,
}

/// Steps the cell `n` times, tracking the speed of peg `peg`.
fn step(world: &mut World, n: usize, max_speed: &mut f64, peg: Option<usize>) {
    for _ in 0..n {
        world.step();
        if let Some(i) = peg
            && let Some(v) = world.peg_velocity_mm_s(i)
        {
            *max_speed = max_speed.max(f64::from(v.length()));
        }
    }
}

fn yaw_of(q: Quat) -> f64 {
    let x = q * Vec3::X;
    f64::from(x.y).atan2(f64::from(x.x))
}

/// Picks the peg that `pose` (taken at simulated time `seen_at_s`) reports from the
/// running belt of `world`, starting from the arm's home pose.
pub fn pick(
    world: &mut World,
    scene: &Scene,
    pose: &VisionPose,
    seen_at_s: f64,
) -> Result<PickReport> {
    if !(pose.centroid_mm.iter().all(|v| v.is_finite())
        && pose.orientation_deg.is_finite()
        && seen_at_s.is_finite())
    {
        return Err(RobotError::Pick(
            "the vision pose has a non-finite value".to_string(),
        ));
    }
    if seen_at_s > world.time_s() + 1e-9 {
        return Err(RobotError::Pick(format!(
            "the image time {seen_at_s} s is in the future"
        )));
    }
    let v_belt = world.belt_speed_mm_s();
    let start_s = world.time_s();
    let predict = |t: f64| {
        [
            pose.centroid_mm[0] + v_belt * (t - seen_at_s),
            pose.centroid_mm[1],
        ]
    };
    let length = scene.pegs.length_mm.0;
    let tcp_z = scene.conveyor.height_mm.0 + length - 10.0;
    let yaw = pose.orientation_deg.to_radians();

    // Intercept: where the peg will be when the joint move ends.
    let home = arm::home();
    let mut arrive = world.time_s();
    let mut ptp = None;
    for _ in 0..4 {
        let p = predict(arrive);
        let above = Transform::tool_down([p[0], p[1], tcp_z + APPROACH_MM], yaw);
        let q = arm::inverse(&above, &home).during("the approach pose")?;
        let m = PtpMove::new(&home, &q)?;
        arrive = world.time_s() + m.duration_s;
        ptp = Some((m, above));
    }
    let (ptp, above) = ptp.ok_or_else(|| RobotError::Pick("no approach".into()))?;
    let p = predict(arrive);
    let grasp = Transform::tool_down([p[0], p[1], tcp_z], yaw);
    let descent = LinMove::new(&above, &grasp, &ptp.to, arm::NEAR_PARTS)?;

    let dt = 1e-3;
    let mut max_speed = 0.0f64;
    // The joint move happens far above the belt.
    step(
        world,
        (ptp.duration_s / dt).round() as usize,
        &mut max_speed,
        None,
    );

    // The peg under the gripper: the one of the class nearest the prediction.
    let here = predict(world.time_s());
    let peg = (0..world.peg_count())
        .filter(|&i| world.peg_shape(i).is_some_and(|s| s.class == pose.class))
        .min_by(|&a, &b| {
            let d = |i: usize| {
                world.peg_pose(i).map_or(f64::MAX, |(p, _)| {
                    (f64::from(p.x) - here[0]).hypot(f64::from(p.y) - here[1])
                })
            };
            d(a).total_cmp(&d(b))
        })
        .ok_or_else(|| RobotError::Pick("no peg of that class on the belt".into()))?;
    let missing = |what: &str| RobotError::Pick(format!("no {what} of peg {peg}"));
    let peg_body = world.peg_body(peg).ok_or_else(|| missing("body"))?;
    let (p0, _) = world.peg_pose(peg).ok_or_else(|| missing("pose"))?;
    let miss = (f64::from(p0.x) - here[0]).hypot(f64::from(p0.y) - here[1]);
    if miss > 10.0 {
        return Err(RobotError::Pick(format!(
            "no {} within 10 mm of the predicted pose ({miss:.1} mm)",
            pose.class
        )));
    }

    let rot = Quat::from_rotation_z(yaw as f32);
    let gripper_at = |t: f64, z: f64| {
        let p = predict(t);
        Pose::from_parts(Vec3::new(p[0] as f32, p[1] as f32, z as f32), rot)
    };
    let start_pose = gripper_at(world.time_s(), tcp_z + APPROACH_MM);
    let gripper = world.rapier_mut().insert_body(
        RigidBodyBuilder::kinematic_position_based()
            .pose(start_pose)
            .can_sleep(false),
    );
    let mut track = |world: &mut World, duration_s: f64, z: &dyn Fn(f64) -> f64| {
        let n = (duration_s / dt).round() as usize;
        for k in 1..=n {
            let t = world.time_s() + dt;
            let pose = gripper_at(t, z(k as f64 * dt));
            if let Some(g) = world.rapier_mut().bodies.get_mut(gripper) {
                g.set_next_kinematic_position(pose);
            }
            step(world, 1, &mut max_speed, Some(peg));
        }
    };
    let prof = descent.profile;
    track(world, prof.duration_s, &|s| {
        tcp_z + APPROACH_MM - prof.position(s)
    });
    track(world, GRIPPER_S, &|_| tcp_z);

    // The fingers close: the peg is held where it is.
    let rapier = world.rapier_mut();
    let g_pose = *rapier
        .bodies
        .get(gripper)
        .ok_or_else(|| missing("gripper"))?
        .position();
    let peg_pose = *rapier
        .bodies
        .get(peg_body)
        .ok_or_else(|| missing("body"))?
        .position();
    let rel = g_pose.inv_mul(&peg_pose);
    let joint = FixedJointBuilder::new()
        .local_frame1(rel)
        .local_frame2(Pose::IDENTITY)
        .contacts_enabled(false);
    rapier.insert_impulse_joint(gripper, peg_body, joint);
    let z_grasp = f64::from(peg_pose.translation.z);

    let lift = LinMove::new(&grasp, &above, &descent.end_joints, arm::NEAR_PARTS)?;
    let lp = lift.profile;
    track(world, lp.duration_s, &|s| tcp_z + lp.position(s));
    let (p_end, _) = world.peg_pose(peg).ok_or_else(|| missing("pose"))?;

    Ok(PickReport {
        grasp_offset_mm: [
            f64::from(rel.translation.x),
            f64::from(rel.translation.y),
            f64::from(rel.translation.z),
        ],
        grasp_angle_deg: yaw_of(rel.rotation).to_degrees(),
        time_s: world.time_s() - start_s,
        lifted_mm: f64::from(p_end.z) - z_grasp,
        max_body_speed_mm_s: max_speed,
    })
}
