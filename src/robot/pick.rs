//! Picking a peg off the running belt from the pose the vision system reported.
//!
//! The robot knows the pose (centroid, orientation, class) at the time of the image and
//! the belt speed, so it predicts where the peg will be and tracks the belt (conveyor
//! tracking): a joint move to 60 mm above the predicted grasp, a straight descent, the
//! gripper's closing, and a straight lift, all timed with the arm's motion profiles. The
//! gripper body follows the prediction in the cell's physics world; when the fingers
//! have closed, the peg is held where it then is relative to the fingers, and that grasp
//! offset is measured and reported (the insertion must live with it).
//!
//! How the fingers close is the [`GripperModel`]: [`GripperModel::Ideal`] (the default,
//! [`pick`]) simulates no fingers, so the peg keeps its whole offset and turn, the worst
//! case for the insertion that follows; [`GripperModel::Jaws`] ([`pick_with`]) closes two
//! flat jaws on the peg in the physics ([`super::grip`]), which centre it across them and
//! turn a square onto its faces, as a real parallel gripper does.

use super::arm::{self, LinMove, PtpMove, Transform};
use super::error::{During, Result, RobotError};
use super::grip::JawSet;
pub use super::grip::{GripperModel, Jaws, JawsReport};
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
    /// The peg's centroid relative to the fingers' centre, in the gripper frame (x along
    /// the jaws' closing axis, y along the jaws, z up), mm: the grasp offset the
    /// insertion must live with.
    pub grasp_offset_mm: [f64; 3],
    /// The peg's turn relative to the gripper about the vertical, degrees.
    pub grasp_angle_deg: f64,
    /// Simulated time from the start of the pick to the end of the lift, s.
    pub time_s: f64,
    /// How far the peg rose with the gripper, mm.
    pub lifted_mm: f64,
    /// Fastest peg speed during the pick, mm/s.
    pub max_body_speed_mm_s: f64,
    /// What the jaws did ([`GripperModel::Jaws`] only).
    pub jaws: Option<JawsReport>,
}

/// How far the open jaws' way down must keep from everything for the world to coast over
/// it, mm: ten times the physics' contact prediction distance (0.2 mm), so that no
/// contact would have been made, let alone felt.
const JAWS_CLEAR_MM: f32 = 2.0;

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

/// How far each body rides on over `steps` steps: a peg by its steady step `rates[i]`
/// ([`World::steady_step_mm`]), anything else not at all.
fn riding<'a>(
    world: &'a World,
    rates: &'a [Vec3],
    steps: usize,
) -> impl Fn(RigidBodyHandle) -> Vec3 + 'a {
    move |body| {
        (0..world.peg_count())
            .position(|i| world.peg_body(i) == Some(body))
            .and_then(|i| rates.get(i))
            .map_or(Vec3::ZERO, |r| *r * steps as f32)
    }
}

/// The gripper body following the belt prediction, one physics step at a time.
struct Follow<'a> {
    gripper: RigidBodyHandle,
    peg: usize,
    /// The gripper's pose at a time (s) and height (mm).
    at: &'a dyn Fn(f64, f64) -> Pose,
    max_speed: f64,
}

impl Follow<'_> {
    /// Moves the gripper for `duration_s` at the height `z(s)`, `s` seconds into the move;
    /// `each(world, s)` runs before each step and ends the move early by returning true.
    /// Returns the steps taken.
    fn run(
        &mut self,
        world: &mut World,
        duration_s: f64,
        z: &dyn Fn(f64) -> f64,
        each: &mut dyn FnMut(&mut World, f64) -> bool,
    ) -> usize {
        let dt = 1e-3;
        let n = (duration_s / dt).round() as usize;
        for k in 1..=n {
            if each(world, (k - 1) as f64 * dt) {
                return k - 1;
            }
            let t = world.time_s() + dt;
            let pose = (self.at)(t, z(k as f64 * dt));
            world.set_next_kinematic_pose(self.gripper, pose);
            step(world, 1, &mut self.max_speed, Some(self.peg));
        }
        n
    }

    /// [`Follow::run`] for the gripper with its open jaws, which coasts as
    /// [`Follow::run_free`] does once the jaws' way down to the move's end is clear
    /// ([`JawSet::path_clear`], by [`JAWS_CLEAR_MM`]): the jaws are then carried to the
    /// end at rest. Returns the steps taken.
    fn run_with_open_jaws(
        &mut self,
        world: &mut World,
        duration_s: f64,
        z: &dyn Fn(f64) -> f64,
        jaws: &mut JawSet,
    ) -> usize {
        let dt = 1e-3;
        let n = (duration_s / dt).round() as usize;
        for k in 1..=n {
            if let Some(rates) = world.steady_step_mm() {
                let left = n - (k - 1);
                let t_end = world.time_s() + left as f64 * dt;
                let end = (self.at)(t_end, z(n as f64 * dt));
                let now = world
                    .rapier()
                    .bodies
                    .get(self.gripper)
                    .map(|b| *b.position());
                if let Some(now) = now
                    && jaws.path_clear(
                        world.rapier(),
                        self.gripper,
                        (now, end),
                        &riding(world, &rates, left),
                        JAWS_CLEAR_MM,
                    )
                {
                    let speed = self.fastest_mm_s(world.belt_speed_mm_s(), (k - 1..n, dt), z);
                    world.coast(left);
                    world.place_kinematic(self.gripper, end);
                    jaws.carry(world.rapier_for_bystanders(), (now, end), speed);
                    return n;
                }
            }
            let t = world.time_s() + dt;
            let pose = (self.at)(t, z(k as f64 * dt));
            world.set_next_kinematic_pose(self.gripper, pose);
            step(world, 1, &mut self.max_speed, Some(self.peg));
        }
        n
    }

    /// [`Follow::run`] for the gripper holding peg `self.peg` by a joint at `held` (the
    /// peg's pose in the gripper frame) on its way up from the belt: once the pegs left on
    /// the belt ride steadily and the held peg's way to the move's end clears everything
    /// by [`JAWS_CLEAR_MM`], the world coasts over the rest and the gripper and the peg
    /// are put at the end. Returns the steps taken.
    ///
    /// The held peg's way is straight by [`JawSet::path_clear`]'s argument: relative to a
    /// peg riding the belt the gripper goes straight up, and the belt, rails and table do
    /// not change along it.
    fn run_holding(
        &mut self,
        world: &mut World,
        duration_s: f64,
        z: &dyn Fn(f64) -> f64,
        held: Pose,
    ) -> usize {
        let dt = 1e-3;
        let n = (duration_s / dt).round() as usize;
        let Some(peg_body) = world.peg_body(self.peg) else {
            return self.run(world, duration_s, z, &mut |_, _| false);
        };
        world.set_held(vec![self.peg]);
        for k in 1..=n {
            if let Some(rates) = world.steady_step_mm() {
                let left = n - (k - 1);
                let end = (self.at)(world.time_s() + left as f64 * dt, z(n as f64 * dt));
                let rapier = world.rapier();
                let Some(peg_now) = rapier.bodies.get(peg_body).map(|b| *b.position()) else {
                    break;
                };
                let travel = (end * held).translation - peg_now.translation;
                let touch = crate::physics::first_touch(
                    rapier,
                    &[(peg_body, travel)],
                    &[self.gripper],
                    &riding(world, &rates, left),
                    JAWS_CLEAR_MM,
                );
                if touch.is_none() {
                    let belt = world.belt_speed_mm_s();
                    let speed = self.fastest_mm_s(belt, (k - 1..n, dt), z);
                    self.max_speed = self.max_speed.max(speed);
                    world.coast(left);
                    world.place_kinematic(self.gripper, end);
                    // The move ends at rest in height, the gripper still following the belt.
                    if let Some(b) = world.rapier_for_bystanders().bodies.get_mut(peg_body) {
                        b.set_position(end * held, true);
                        b.set_linvel(Vec3::new(belt as f32, 0.0, 0.0), true);
                        b.set_angvel(Vec3::ZERO, true);
                    }
                    world.set_held(Vec::new());
                    return n;
                }
            }
            let t = world.time_s() + dt;
            let pose = (self.at)(t, z(k as f64 * dt));
            world.set_next_kinematic_pose(self.gripper, pose);
            step(world, 1, &mut self.max_speed, Some(self.peg));
        }
        world.set_held(Vec::new());
        n
    }

    /// The gripper's fastest speed over the steps `steps` of `dt` s of a move at the
    /// height `z(s)` that follows the belt at `belt_mm_s`, mm/s.
    fn fastest_mm_s(
        &self,
        belt_mm_s: f64,
        (steps, dt): (std::ops::Range<usize>, f64),
        z: &dyn Fn(f64) -> f64,
    ) -> f64 {
        steps
            .map(|k| {
                let dz = (z((k + 1) as f64 * dt) - z(k as f64 * dt)) / dt;
                belt_mm_s.hypot(dz)
            })
            .fold(0.0, f64::max)
    }

    /// [`Follow::run`] for a gripper that touches nothing (no fingers in the physics):
    /// once the peg holds steady on the belt the gripper is put at the move's end and the
    /// world coasts ([`World::coast`]) over the rest, since nothing it does can reach the
    /// peg. Returns the steps taken.
    fn run_free(&mut self, world: &mut World, duration_s: f64, z: &dyn Fn(f64) -> f64) -> usize {
        let dt = 1e-3;
        let n = (duration_s / dt).round() as usize;
        for k in 1..=n {
            if world.is_steady() {
                let left = n - (k - 1);
                let t = world.time_s() + left as f64 * dt;
                world.place_kinematic(self.gripper, (self.at)(t, z(n as f64 * dt)));
                world.coast(left);
                return n;
            }
            let t = world.time_s() + dt;
            let pose = (self.at)(t, z(k as f64 * dt));
            world.set_next_kinematic_pose(self.gripper, pose);
            step(world, 1, &mut self.max_speed, Some(self.peg));
        }
        n
    }
}

/// Picks the peg that `pose` (taken at simulated time `seen_at_s`) reports from the
/// running belt of `world`, starting from the arm's home pose, with the ideal gripper.
pub fn pick(
    world: &mut World,
    scene: &Scene,
    pose: &VisionPose,
    seen_at_s: f64,
) -> Result<PickReport> {
    pick_with(world, scene, pose, seen_at_s, &GripperModel::Ideal)
}

/// [`pick`] with the gripper `model`: [`GripperModel::Ideal`] gives [`pick`]'s result.
pub fn pick_with(
    world: &mut World,
    scene: &Scene,
    pose: &VisionPose,
    seen_at_s: f64,
    model: &GripperModel,
) -> Result<PickReport> {
    pick_coasting(world, scene, pose, seen_at_s, model, true)
}

/// [`pick_with`], the jaws' free travel as they close coasted (`coast`, as
/// [`coast_free_closing`] does) or stepped.
fn pick_coasting(
    world: &mut World,
    scene: &Scene,
    pose: &VisionPose,
    seen_at_s: f64,
    model: &GripperModel,
    coast: bool,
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
    if let GripperModel::Jaws(j) = model {
        j.check()?;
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
    let max_speed = 0.0f64;
    // The joint move happens far above the belt, where the peg rides it (or rests on it)
    // untouched: once it holds steady the world coasts.
    world.advance((ptp.duration_s / dt).round() as usize);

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
    let mut jaws = match model {
        GripperModel::Ideal => None,
        GripperModel::Jaws(j) => Some(JawSet::attach(
            world.rapier_mut(),
            gripper,
            start_pose,
            *j,
            scene.pegs.friction.0,
            10.0 - j.pad_centre_below_top_mm,
        )?),
    };
    let mut follow = Follow {
        gripper,
        peg,
        at: &gripper_at,
        max_speed,
    };
    let prof = descent.profile;
    let descend = |s: f64| tcp_z + APPROACH_MM - prof.position(s);
    match jaws.as_mut() {
        Some(set) => {
            // Open, the jaws touch nothing until the move's end is near; the coast checks.
            world.set_bystanders(set.bodies());
            let steps = follow.run_with_open_jaws(world, prof.duration_s, &descend, set);
            world.set_bystanders(Vec::new());
            steps
        }
        None => follow.run_free(world, prof.duration_s, &descend),
    };

    // The fingers close.
    let rel_of = |world: &mut World| -> Result<Pose> {
        let rapier = world.rapier();
        let g = *rapier
            .bodies
            .get(gripper)
            .ok_or_else(|| missing("gripper"))?
            .position();
        let p = *rapier
            .bodies
            .get(peg_body)
            .ok_or_else(|| missing("body"))?
            .position();
        Ok(g.inv_mul(&p))
    };
    let jaws_report = match jaws.as_mut() {
        None => {
            follow.run_free(world, GRIPPER_S, &|_| tcp_z);
            None
        }
        Some(set) => Some(close_jaws(
            world,
            &mut follow,
            set,
            &rel_of,
            rot,
            tcp_z,
            coast,
        )?),
    };

    // The peg is held where the fingers left it.
    let rel = rel_of(world)?;
    if let Some(set) = jaws.take() {
        set.remove(world.rapier_mut());
    }
    let rapier = world.rapier_mut();
    let joint = FixedJointBuilder::new()
        .local_frame1(rel)
        .local_frame2(Pose::IDENTITY)
        .contacts_enabled(false);
    rapier.insert_impulse_joint(gripper, peg_body, joint);
    let (p_grasp, _) = world.peg_pose(peg).ok_or_else(|| missing("pose"))?;
    let z_grasp = f64::from(p_grasp.z);

    let lift = LinMove::new(&grasp, &above, &descent.end_joints, arm::NEAR_PARTS)?;
    let lp = lift.profile;
    let lift_z = |s: f64| tcp_z + lp.position(s);
    if coast {
        follow.run_holding(world, lp.duration_s, &lift_z, rel);
    } else {
        follow.run(world, lp.duration_s, &lift_z, &mut |_, _| false);
    }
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
        max_body_speed_mm_s: follow.max_speed,
        jaws: jaws_report,
    })
}

/// Fewer coasted steps than this are stepped (see [`coast_free_closing`]), ms: the jaws
/// start their closing at rest, and their drive's transient (a rate above 700 per s for
/// grip forces from 10 N, `JawSet::place_closing`) has decayed below 1e-6 after it.
const MIN_COASTED_STEPS: usize = 20;

/// Stands in for the steps of the closing in which the jaws touch nothing: with the pegs
/// riding steadily ([`World::steady_step_mm`]) and the jaws' straight way (the gripper
/// following the belt, the drive closing them at its speed) clear of everything by
/// [`JAWS_CLEAR_MM`] for at least [`MIN_COASTED_STEPS`] steps, the world coasts over
/// them and the jaws are put where the drive has taken them. Returns the steps coasted
/// (0: none, the closing is stepped from its start).
///
/// The jaws then close their last [`JAWS_CLEAR_MM`] before the peg in the physics, at the
/// drive's speed, as they did: the grip and the peg's shift and turn come from those
/// steps. Of a closing's 0.29 s the jaws travel about 0.25 s before they touch.
fn coast_free_closing(
    world: &mut World,
    follow: &Follow<'_>,
    set: &mut JawSet,
    tcp_z: f64,
) -> usize {
    let dt = 1e-3;
    let Some(rates) = world.steady_step_mm() else {
        return 0;
    };
    let p = *set.params();
    let Some(now) = world
        .rapier()
        .bodies
        .get(follow.gripper)
        .map(|b| *b.position())
    else {
        return 0;
    };
    // The whole stroke's time, the farthest the jaws could go before they stop.
    let full = (p.closing_time_s / dt).floor() as usize;
    let end = (follow.at)(world.time_s() + full as f64 * dt, tcp_z);
    let fraction = set.closing_clear(
        world.rapier(),
        follow.gripper,
        (now, end),
        &riding(world, &rates, full),
        JAWS_CLEAR_MM,
    );
    let n = (f64::from(fraction) * full as f64).floor() as usize;
    if n < MIN_COASTED_STEPS {
        return 0;
    }
    world.coast(n);
    let to = (follow.at)(world.time_s(), tcp_z);
    world.place_kinematic(follow.gripper, to);
    let gripper_mm_s = (to.translation - now.translation) / (n as f64 * dt) as f32;
    let closed_mm = (p.closing_speed_mm_s() * n as f64 * dt).min(p.stroke_per_jaw_mm);
    // At the stroke's end the drive holds the jaws (an empty grasp, which then fails).
    let closing_mm_s = if closed_mm < p.stroke_per_jaw_mm {
        p.closing_speed_mm_s()
    } else {
        0.0
    };
    set.place_closing(
        world.rapier_for_bystanders(),
        (now, to),
        closed_mm,
        (gripper_mm_s, closing_mm_s),
    );
    n
}

/// Closes the jaws `set` on the peg while the gripper holds its grasp height `tcp_z`
/// over the belt, until the grip force is reached (an error if the stroke and twice the
/// closing time pass without it). `rel_of` gives the peg's pose in the gripper frame.
fn close_jaws(
    world: &mut World,
    follow: &mut Follow<'_>,
    set: &mut JawSet,
    rel_of: &dyn Fn(&mut World) -> Result<Pose>,
    rot: Quat,
    tcp_z: f64,
    coast: bool,
) -> Result<JawsReport> {
    let before = rel_of(world)?;
    let x_axis = rot * Vec3::X;
    let limit_s = 2.0 * set.params().closing_time_s;
    let mut gripped = false;
    let mut deepest = 0.0f64;
    let coasted = if coast {
        coast_free_closing(world, follow, set, tcp_z)
    } else {
        0
    };
    let dt = 1e-3;
    let left_s = limit_s - coasted as f64 * dt;
    let steps = coasted
        + follow.run(world, left_s, &|_| tcp_z, &mut |world, s| {
            let s = s + coasted as f64 * dt;
            if s > 0.0 {
                deepest = deepest.max(world.max_penetration_mm());
                if set.after_step(world.rapier_mut(), x_axis) {
                    gripped = true;
                    return true;
                }
            }
            set.drive(world.rapier_mut(), s);
            false
        });
    let squeeze_n = set.squeeze_n(world.rapier_mut(), x_axis);
    if !gripped {
        return Err(RobotError::Pick(format!(
            "the jaws closed for {limit_s} s without reaching the grip force of {} N \
             (they press with {:.1} N and {:.1} N)",
            set.params().grip_force_n,
            squeeze_n[0],
            squeeze_n[1]
        )));
    }
    let after = rel_of(world)?;
    Ok(JawsReport {
        closing_s: steps as f64 * 1e-3,
        squeeze_n: set.held_n(),
        moved_mm: [
            f64::from(after.translation.x - before.translation.x),
            f64::from(after.translation.y - before.translation.y),
        ],
        turned_deg: (yaw_of(after.rotation) - yaw_of(before.rotation)).to_degrees(),
        max_jaw_speed_mm_s: set.max_speed_mm_s(),
        peak_penetration_mm: deepest,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A settled world with the running belt, the peg of `class` at (-40, -200) mm turned
    /// by `yaw_deg` and the other pegs far from it along the belt, and the pose vision
    /// would report for it from `off_mm` along the cell's x.
    fn belt_with(class: Class, yaw_deg: f32, off_mm: f64) -> (Scene, World, VisionPose) {
        let scene = Scene::default();
        let mut world = World::new(&scene, 5).expect("the default cell");
        world.settle(1.0).expect("the pegs settle");
        let z = (scene.conveyor.height_mm.0 + scene.pegs.length_mm.0 / 2.0) as f32;
        let mut far = [-260.0f32, 200.0].into_iter();
        for j in 0..world.peg_count() {
            let mine = world.peg_shape(j).is_some_and(|s| s.class == class);
            let (x, yaw) = if mine {
                (-40.0, yaw_deg)
            } else {
                (far.next().expect("three pegs"), 0.0)
            };
            let q = Quat::from_rotation_z(yaw.to_radians());
            world
                .place_peg(j, Vec3::new(x, -200.0, z), q)
                .expect("a peg");
        }
        world.set_belt_speed_mm_s(scene.conveyor.speed_mm_s.0);
        for _ in 0..200 {
            world.step();
        }
        let i = (0..world.peg_count())
            .find(|&j| world.peg_shape(j).is_some_and(|s| s.class == class))
            .expect("the peg");
        let (p, q) = world.peg_pose(i).expect("its pose");
        let pose = VisionPose {
            centroid_mm: [f64::from(p.x) + off_mm, f64::from(p.y)],
            orientation_deg: yaw_of(q).to_degrees(),
            class,
        };
        (scene, world, pose)
    }

    #[test]
    fn coasting_the_jaws_free_travel_grips_as_stepping_it_does() {
        // Cause: the jaws' 0.25 s of travel before they touch the peg was stepped at 1 ms,
        // most of a jawed pick's cost. Coasted, the same closing must end in the same grip,
        // to within the contacts' own softness: the pads sink 0.013-0.023 mm into the peg,
        // and shifting the vision pose by 1 um moves the stepped pick's grasp by up to
        // 0.007 mm and 0.03 deg and its squeeze by up to 28 N (measured on these cases).
        // Coasted, the round peg's grasp moved 0.023 mm along the jaws (where only
        // friction holds it) and 0.018 mm in height, the squares' 0.006 mm and 0.012 deg.
        let model = GripperModel::Jaws(Jaws::default());
        for (class, yaw_deg, off_mm) in [
            (Class::Circle, 0.0, 1.5),
            (Class::Square, 8.0, -1.0),
            (Class::RadiusedSquare, -5.0, 0.5),
        ] {
            let [stepped, coasted] = [false, true].map(|coast| {
                let (scene, mut world, pose) = belt_with(class, yaw_deg, off_mm);
                let seen = world.time_s();
                let r = pick_coasting(&mut world, &scene, &pose, seen, &model, coast)
                    .expect("the pick");
                (r, world.time_s())
            });
            let (s, c) = (&stepped.0, &coasted.0);
            let (sj, cj) = (
                s.jaws.as_ref().expect("jaws"),
                c.jaws.as_ref().expect("jaws"),
            );
            let near = |a: f64, b: f64, tol: f64| (a - b).abs() <= tol;
            for k in 0..3 {
                assert!(
                    near(s.grasp_offset_mm[k], c.grasp_offset_mm[k], 0.03),
                    "{class}: grasp offset {:?} stepped, {:?} coasted",
                    s.grasp_offset_mm,
                    c.grasp_offset_mm
                );
            }
            assert!(
                near(s.grasp_angle_deg, c.grasp_angle_deg, 0.05),
                "{class}: {} deg stepped, {} coasted",
                s.grasp_angle_deg,
                c.grasp_angle_deg
            );
            for k in 0..2 {
                assert!(
                    near(sj.moved_mm[k], cj.moved_mm[k], 0.03),
                    "{class}: {sj:?} {cj:?}"
                );
                assert!(
                    near(sj.squeeze_n[k], cj.squeeze_n[k], 30.0),
                    "{class}: {sj:?} {cj:?}"
                );
            }
            assert!(
                near(sj.turned_deg, cj.turned_deg, 0.05),
                "{class}: {sj:?} {cj:?}"
            );
            assert!(
                near(sj.closing_s, cj.closing_s, 2e-3),
                "{class}: {sj:?} {cj:?}"
            );
            assert!(
                near(sj.max_jaw_speed_mm_s, cj.max_jaw_speed_mm_s, 1.0),
                "{sj:?} {cj:?}"
            );
            assert!(near(s.time_s, c.time_s, 2e-3) && near(stepped.1, coasted.1, 2e-3));
        }
    }

    #[test]
    fn coasting_the_lift_leaves_the_peg_and_the_belt_as_stepping_it_does() {
        // Cause: the lift's 0.49 s was stepped at 1 ms with the peg held clear of
        // everything, about 5 ms of each pick. Coasted once the held peg's way up clears
        // the belt by 2 mm, the peg must end where the gripper holds it and the pegs left
        // on the belt where they ride.
        for class in [Class::Circle, Class::Square, Class::RadiusedSquare] {
            let [stepped, coasted] = [false, true].map(|coast| {
                let (scene, mut world, pose) = belt_with(class, 10.0, 0.8);
                let seen = world.time_s();
                let r = pick_coasting(&mut world, &scene, &pose, seen, &GripperModel::Ideal, coast)
                    .expect("the pick");
                let poses: Vec<_> = (0..world.peg_count())
                    .map(|i| world.peg_pose(i).expect("a peg"))
                    .collect();
                (r, poses, world.time_s())
            });
            let (s, c) = (&stepped.0, &coasted.0);
            assert_eq!(s.grasp_offset_mm, c.grasp_offset_mm, "{class}");
            assert!(
                (s.lifted_mm - c.lifted_mm).abs() < 1e-3,
                "{class}: {s:?} {c:?}"
            );
            assert!(
                (s.max_body_speed_mm_s - c.max_body_speed_mm_s).abs() < 0.5,
                "{class}: {s:?} {c:?}"
            );
            assert!((stepped.2 - coasted.2).abs() < 1e-9, "{class}");
            for ((ps, qs), (pc, qc)) in stepped.1.iter().zip(&coasted.1) {
                // A coast moves a riding peg on by its mean step (measured: 0.0011 mm off
                // the stepped place after the lift's 0.44 s).
                assert!(
                    (*ps - *pc).length() < 0.01,
                    "{class}: {ps} stepped, {pc} coasted"
                );
                assert!(qs.angle_between(*qc) < 1e-4, "{class}: {qs} {qc}");
            }
        }
    }
}
