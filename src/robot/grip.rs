//! The gripper's two parallel jaws as bodies in the physics, for [`super::pick`].
//!
//! A pneumatic parallel gripper (a SCHUNK PGN-plus class: a piston driving both jaws
//! through a wedge hook) closes its jaws symmetrically at a speed the exhaust throttle
//! sets and stalls at the force the pressure sets. Simulated here: two dynamic jaw bodies,
//! each on a prismatic joint of the gripper body, whose force-based motors track one
//! common, symmetric stroke (the wedge hook keeps the jaws in step) and saturate at half
//! the grip force each (the piston's force). The pads touch the peg with Coulomb friction
//! while the peg stands on the belt, so the jaws push a round peg to their centre across
//! the closing axis and turn a square one onto its faces when the friction lets them.
//!
//! The grip is reached when both jaws press with nine tenths of their share of the grip
//! force for [`HOLD_STEPS`] steps, read from the solver contacts the wrist sensor reads
//! ([`super::sensor::contact_wrench_mn`]).
//!
//! Why a square turns, or not (the test in `tests/robot/grip.rs` holds the twin to it):
//! a square of side `2h` turned by `θ` between flat jaws touches them at two opposite
//! corners, joined by a diagonal that meets the jaws' normal at `45° - θ`. With only
//! these two contacts the peg is a two-force body: it stays (jams) if the diagonal lies
//! inside both friction cones, `45° - θ <= atan(μ)`, and is turned to its faces otherwise.
//! So the jaws square a peg turned by less than `45° - atan(μ)`: 28° at μ = 0.3, 13.6° at
//! the default aluminium-on-steel μ = 0.61, never at μ = 1 (rubber pads). Measured in the
//! twin (belt friction and the finite squeeze add a little): squared up to 12° and jammed
//! from 12.5° at μ = 0.61, squared up to 27° and jammed from 28° at μ = 0.3.

use super::error::{Result, RobotError};
use super::sensor::contact_wrench_mn;
use glam::Vec3;
use rapier3d::prelude::*;

/// How the gripper takes hold of the peg in [`super::pick::pick_with`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum GripperModel {
    /// The peg is fixed to the gripper where it lies when the gripper time is over: no
    /// fingers in the physics, the peg keeps its whole offset and turn (the worst case).
    #[default]
    Ideal,
    /// Two flat jaws close on the peg in the physics, centring and squaring it.
    Jaws(Jaws),
}

/// The jaws of a pneumatic parallel gripper and the fingers' pads on them. The closing
/// axis is the gripper's x axis; the jaws' width runs along its y axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Jaws {
    /// Width of each pad along the jaws (gripper y), mm. Fingers made for the part: 30 mm
    /// covers the 25 mm pegs' faces and the corner of a square turned up to 45 degrees
    /// (12.5 mm from the centre) with 2.5 mm to spare. Plausible range 5-100 mm.
    pub pad_width_mm: f64,
    /// Height of each pad along the peg's axis, mm. 16 mm: the pads hold the peg from 2 to
    /// 18 mm below its top, about the fingers' centre 10 mm below it. Plausible 3-60 mm.
    pub pad_height_mm: f64,
    /// Gap between the two pads when open, mm. 44 mm: clears the square's 35.4 mm diagonal
    /// plus the chapter's +-3 mm vision error on either side (41.4 mm); with the stroke it
    /// closes to 24 mm, 0.5 mm per jaw of reserve beyond the 25 mm peg. Plausible 2-300 mm.
    pub open_gap_mm: f64,
    /// Stroke of each jaw, mm: 10 mm, the SCHUNK PGN-plus 100 catalogue's stroke per jaw
    /// (PGN-plus sizes 40-380 span 2-45 mm). Plausible 1-50 mm.
    pub stroke_per_jaw_mm: f64,
    /// Time the jaws take over their whole stroke, s: the cell's gripper time
    /// [`super::GRIPPER_S`], 0.3 s. A pneumatic gripper's closing time is set by its
    /// exhaust throttles: the catalogue's unthrottled times for this size are below
    /// 0.1 s. Plausible 0.02-2 s.
    pub closing_time_s: f64,
    /// Grip force, the sum of both jaws' forces as the SCHUNK catalogues define it, N.
    /// 300 N: the PGN-plus 100 class grips with several hundred newtons at its nominal
    /// 6 bar, less at a reduced pressure. Plausible 10-5000 N.
    pub grip_force_n: f64,
    /// Coulomb friction coefficient between the pads and the peg: 0.61, dry aluminium on
    /// mild steel (static; 0.47 sliding), the Engineering ToolBox's table after Marks'
    /// Standard Handbook. Ground steel pads lightly oiled: about 0.3; rubber pads about
    /// 1 (which never turn a square, see the module docs). Plausible 0-2.
    pub pad_friction: f64,
    /// Depth of the pads' centre below the peg top, mm: 10 mm, where the insertion
    /// (`robot::insert`) puts the fingers' centre. The gripper frame (the reported grasp)
    /// stays at 10 mm; the pads move with this. Plausible 1-(length - 1) mm.
    pub pad_centre_below_top_mm: f64,
}

impl Default for Jaws {
    fn default() -> Self {
        Jaws {
            pad_width_mm: 30.0,
            pad_height_mm: 16.0,
            open_gap_mm: 44.0,
            stroke_per_jaw_mm: 10.0,
            closing_time_s: super::GRIPPER_S,
            grip_force_n: 300.0,
            pad_friction: 0.61,
            pad_centre_below_top_mm: 10.0,
        }
    }
}

impl Jaws {
    /// Whether the values make a gripper: positive sizes and times, a stroke that leaves
    /// the closed jaws apart, a non-negative friction.
    pub fn check(&self) -> Result<()> {
        let positive = [
            ("pad_width_mm", self.pad_width_mm),
            ("pad_height_mm", self.pad_height_mm),
            ("open_gap_mm", self.open_gap_mm),
            ("stroke_per_jaw_mm", self.stroke_per_jaw_mm),
            ("closing_time_s", self.closing_time_s),
            ("grip_force_n", self.grip_force_n),
            ("pad_centre_below_top_mm", self.pad_centre_below_top_mm),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(RobotError::Request(format!(
                    "jaws: {name} must be finite and > 0, got {v}"
                )));
            }
        }
        if !(self.pad_friction.is_finite() && self.pad_friction >= 0.0) {
            return Err(RobotError::Request(format!(
                "jaws: pad_friction must be finite and >= 0, got {}",
                self.pad_friction
            )));
        }
        if self.closed_gap_mm() <= 0.0 {
            return Err(RobotError::Request(format!(
                "jaws: a stroke of 2 x {} mm closes an opening of {} mm past zero",
                self.stroke_per_jaw_mm, self.open_gap_mm
            )));
        }
        Ok(())
    }

    /// The gap between the pads at the end of the stroke, mm.
    pub fn closed_gap_mm(&self) -> f64 {
        self.open_gap_mm - 2.0 * self.stroke_per_jaw_mm
    }

    /// The closing speed of each jaw, mm/s.
    pub fn closing_speed_mm_s(&self) -> f64 {
        self.stroke_per_jaw_mm / self.closing_time_s
    }
}

/// What the jaws did in a pick.
#[derive(Clone, Debug, PartialEq)]
pub struct JawsReport {
    /// Time from the jaws starting to close to the grip, s.
    pub closing_s: f64,
    /// Each jaw's normal force on the peg over the steps that reached the grip (the -x
    /// jaw first), N.
    pub squeeze_n: [f64; 2],
    /// How far the jaws moved the peg in the gripper frame while closing (x across the
    /// jaws, y along them), mm.
    pub moved_mm: [f64; 2],
    /// How far the jaws turned the peg about the vertical while closing, degrees.
    pub turned_deg: f64,
    /// Fastest jaw speed in the cell frame while the jaws were in the world, mm/s.
    pub max_jaw_speed_mm_s: f64,
    /// Deepest contact penetration in the cell while the jaws closed, mm.
    pub peak_penetration_mm: f64,
}

/// Steps over which each jaw's force is averaged, and must reach its share of the grip
/// force: 5 ms, a pressure switch's reading, which settles past the impact of a face
/// meeting a pad and does not follow the contacts' chatter from step to step.
pub const HOLD_STEPS: usize = 5;

/// Thickness of a pad along the closing axis, mm: an aluminium finger's; thick enough
/// that a 1 ms step never carries a peg corner through it.
const PAD_THICKNESS_MM: f32 = 8.0;
/// Effective mass at each jaw per newton of its force, kg/N, and its least value, kg:
/// the jaw, its finger and the piston's share through the wedge hook (a few tenths of a
/// kilogram). The mass grows with the force because rapier's soft contacts creep under
/// a force large for the bodies' masses (measured: 150 N on a 0.1 kg jaw sank the pad 1 mm
/// into the peg in 30 ms; on 1 kg it rests 0.013 mm deep); the closing is slow enough
/// (33 mm/s) for the mass not to matter otherwise.
const JAW_KG_PER_N: f64 = 1.0 / 150.0;
/// The least effective jaw mass, kg.
const JAW_MIN_KG: f64 = 0.2;
/// How far the drive's stroke runs past a stalled jaw for its whole force, mm. The
/// wedge hook is stiff: a few hundredths of a millimetre keeps the jaws in step (the
/// peg's offset across them stays below it) and the contact soft enough to settle.
const STALL_TRAVEL_MM: f32 = 0.05;

/// A jaw's drive: its share of the grip force (mN), effective mass (kg), and the
/// stiffness (mN/mm) and critical damping (mN s/mm) of its motor.
struct Drive {
    share: f32,
    mass: f32,
    k: f32,
    c: f32,
}

impl Drive {
    fn of(p: &Jaws) -> Drive {
        let share_n = p.grip_force_n / 2.0;
        let mass = (share_n * JAW_KG_PER_N).max(JAW_MIN_KG) as f32;
        let share = (share_n * 1e3) as f32;
        let k = share / STALL_TRAVEL_MM;
        Drive {
            share,
            mass,
            k,
            c: 2.0 * (k * mass).sqrt(),
        }
    }
}

/// The two jaws in the world: which side each is (-1 for the jaw at -x), its body and
/// the joint that drives it.
pub(crate) struct JawSet {
    jaws: [(f32, RigidBodyHandle, ImpulseJointHandle); 2],
    params: Jaws,
    max_speed_mm_s: f64,
    /// Each jaw's last [`HOLD_STEPS`] forces, N, oldest first.
    recent_n: Vec<[f64; 2]>,
}

impl JawSet {
    /// Puts the open jaws on `gripper` (a body at `gripper_pose`), their pads' centres
    /// `pad_z_mm` above the gripper frame's origin; `peg_friction` is the peg colliders'
    /// coefficient, for the pair's coefficient to be the pads' own.
    pub(crate) fn attach(
        world: &mut PhysicsWorld,
        gripper: RigidBodyHandle,
        gripper_pose: Pose,
        params: Jaws,
        peg_friction: f64,
        pad_z_mm: f64,
    ) -> Result<JawSet> {
        params.check()?;
        // rapier combines two colliders' coefficients by the higher-ranked rule; with
        // Multiply on the pad and the peg's rule Average, the pair's coefficient is
        // pad * peg, so the pad carries mu / peg. With a frictionless peg the product
        // is lost: then Max gives the pad's own.
        let (friction, rule) = if peg_friction > 0.0 {
            (
                params.pad_friction / peg_friction,
                CoefficientCombineRule::Multiply,
            )
        } else {
            (params.pad_friction, CoefficientCombineRule::Max)
        };
        let half_open = (params.open_gap_mm / 2.0) as f32;
        let half_closed = (params.closed_gap_mm() / 2.0) as f32;
        let t = PAD_THICKNESS_MM;
        let (w, h) = (params.pad_width_mm as f32, params.pad_height_mm as f32);
        let Drive {
            share,
            mass: m,
            k,
            c,
        } = Drive::of(&params);
        let inertia = Vec3::new(
            m * (w * w + h * h) / 12.0,
            m * (t * t + h * h) / 12.0,
            m * (t * t + w * w) / 12.0,
        );
        let z = pad_z_mm as f32;
        let mut jaws = Vec::with_capacity(2);
        for side in [-1.0f32, 1.0] {
            let at = Vec3::new(side * (half_open + t / 2.0), 0.0, z);
            let body = world.insert_body(
                RigidBodyBuilder::dynamic()
                    .pose(gripper_pose * Pose::from_translation(at))
                    .additional_mass_properties(MassProperties::new(Vec3::ZERO, m, inertia))
                    .gravity_scale(0.0)
                    .can_sleep(false),
            );
            world.insert_collider(
                ColliderBuilder::cuboid(t / 2.0, w / 2.0, h / 2.0)
                    .density(0.0)
                    .friction(friction as f32)
                    .friction_combine_rule(rule),
                Some(body),
            );
            // The joint's coordinate is the inner face's position along the gripper's x.
            let (near, far) = (side * half_closed, side * half_open);
            let joint = PrismaticJointBuilder::new(Vec3::X)
                .local_anchor1(Vec3::new(0.0, 0.0, z))
                .local_anchor2(Vec3::new(-side * t / 2.0, 0.0, 0.0))
                .limits([near.min(far), near.max(far)])
                .motor_model(MotorModel::ForceBased)
                .set_motor(far, 0.0, k, c)
                .motor_max_force(share)
                .contacts_enabled(false);
            let handle = world.insert_impulse_joint(gripper, body, joint);
            jaws.push((side, body, handle));
        }
        Ok(JawSet {
            jaws: [jaws[0], jaws[1]],
            params,
            max_speed_mm_s: 0.0,
            recent_n: Vec::with_capacity(HOLD_STEPS + 1),
        })
    }

    /// Sets the drive's stroke for `closing_s` seconds into the closing: both jaws'
    /// targets move in step at the closing speed until the stroke's end.
    pub(crate) fn drive(&self, world: &mut PhysicsWorld, closing_s: f64) {
        let p = &self.params;
        let travelled = (p.closing_speed_mm_s() * closing_s).min(p.stroke_per_jaw_mm);
        let half_gap = (p.open_gap_mm / 2.0 - travelled) as f32;
        let speed = if travelled < p.stroke_per_jaw_mm {
            p.closing_speed_mm_s() as f32
        } else {
            0.0
        };
        let Drive { k, c, .. } = Drive::of(p);
        for &(side, _, joint) in &self.jaws {
            if let Some(j) = world.impulse_joints.get_mut(joint, true) {
                j.data
                    .set_motor(JointAxis::LinX, side * half_gap, -side * speed, k, c);
            }
        }
    }

    /// Each jaw's normal force on the peg (along the closing axis `x_axis`, world), N.
    pub(crate) fn squeeze_n(&self, world: &PhysicsWorld, x_axis: Vec3) -> [f64; 2] {
        let mut out = [0.0; 2];
        for (o, &(side, body, _)) in out.iter_mut().zip(&self.jaws) {
            let about = world
                .bodies
                .get(body)
                .map_or(Vec3::ZERO, |b| b.translation());
            let (f, _) = contact_wrench_mn(world, body, about);
            // The peg pushes each jaw outwards, along its side of the axis.
            *o = f64::from(side * f.dot(x_axis)) * 1e-3;
        }
        out
    }

    /// Each jaw's mean force over the last [`HOLD_STEPS`] steps, N: what the grip is
    /// reached on (a single step's force on a round peg swings by 10 %).
    pub(crate) fn held_n(&self) -> [f64; 2] {
        let n = self.recent_n.len().max(1) as f64;
        [0, 1].map(|k| self.recent_n.iter().map(|f| f[k]).sum::<f64>() / n)
    }

    /// Notes the jaws' speeds and forces after a step; true once the grip is reached.
    pub(crate) fn after_step(&mut self, world: &PhysicsWorld, x_axis: Vec3) -> bool {
        for &(_, body, _) in &self.jaws {
            if let Some(b) = world.bodies.get(body) {
                self.max_speed_mm_s = self.max_speed_mm_s.max(f64::from(b.linvel().length()));
            }
        }
        let need = 0.9 * self.params.grip_force_n / 2.0;
        self.recent_n.push(self.squeeze_n(world, x_axis));
        if self.recent_n.len() > HOLD_STEPS {
            self.recent_n.remove(0);
        }
        let mean = |k: usize| self.recent_n.iter().map(|f| f[k]).sum::<f64>() / HOLD_STEPS as f64;
        self.recent_n.len() == HOLD_STEPS && mean(0) >= need && mean(1) >= need
    }

    /// Whether the jaws, carried by `gripper` from its pose `from` to `to` in a straight
    /// line (the pegs riding on by `shift_of(body)` meanwhile), stay `margin_mm` clear of
    /// every collider but their own and the gripper's all the way.
    ///
    /// The true move is not straight: the gripper follows the belt in x while it descends
    /// on a profile. But relative to a peg riding the belt it is straight down, and the
    /// cell's other colliders (belt, rails, table) do not change along x, so a straight
    /// sweep meets what the true move meets.
    pub(crate) fn path_clear(
        &self,
        world: &PhysicsWorld,
        gripper: RigidBodyHandle,
        (from, to): (Pose, Pose),
        shift_of: &dyn Fn(RigidBodyHandle) -> Vec3,
        margin_mm: f32,
    ) -> bool {
        let carried = |_: f32, at: &Pose| (to * from.inv_mul(at)).translation - at.translation;
        self.sweep(world, gripper, &carried, shift_of, margin_mm)
            .is_none()
    }

    /// How much of their remaining stroke the jaws close, while `gripper` goes from its
    /// pose `from` to `to` in a straight line as they do (the pegs riding on by
    /// `shift_of(body)` meanwhile), before they come within `margin_mm` of any collider
    /// but their own and the gripper's: a fraction of the way, 1 if they touch nothing.
    ///
    /// During the closing the gripper holds its height and follows the belt at a steady
    /// speed, and the drive moves the jaws at a steady speed along the closing axis
    /// ([`JawSet::drive`]), so the jaws' way is straight.
    pub(crate) fn closing_clear(
        &self,
        world: &PhysicsWorld,
        gripper: RigidBodyHandle,
        (from, to): (Pose, Pose),
        shift_of: &dyn Fn(RigidBodyHandle) -> Vec3,
        margin_mm: f32,
    ) -> f32 {
        let stroke = self.stroke_left_mm(world, gripper) as f32;
        let closed = |side: f32, at: &Pose| {
            let mut rel = from.inv_mul(at);
            rel.translation.x -= side * stroke;
            (to * rel).translation - at.translation
        };
        self.sweep(world, gripper, &closed, shift_of, margin_mm)
            .unwrap_or(1.0)
    }

    /// How far the jaws are from their stroke's end, mm (the first jaw's).
    fn stroke_left_mm(&self, world: &PhysicsWorld, gripper: RigidBodyHandle) -> f64 {
        let (Some(g), Some(j)) = (world.bodies.get(gripper), world.bodies.get(self.jaws[0].1))
        else {
            return 0.0;
        };
        let side = self.jaws[0].0;
        let inner =
            side * g.position().inv_mul(j.position()).translation.x - PAD_THICKNESS_MM / 2.0;
        (f64::from(inner) - self.params.closed_gap_mm() / 2.0).max(0.0)
    }

    /// The least fraction of the jaws' travel `travel(side, pose)` (each jaw's, from its
    /// pose) at which a pad comes within `margin_mm` of a collider that is not the
    /// jaws' or the gripper's (those shifted by `shift_of(body)` over the whole travel);
    /// `None` if none does ([`crate::physics::first_touch`]).
    fn sweep(
        &self,
        world: &PhysicsWorld,
        gripper: RigidBodyHandle,
        travel: &dyn Fn(f32, &Pose) -> Vec3,
        shift_of: &dyn Fn(RigidBodyHandle) -> Vec3,
        margin_mm: f32,
    ) -> Option<f32> {
        let mut movers = Vec::with_capacity(2);
        for &(side, body, _) in &self.jaws {
            let Some(jaw) = world.bodies.get(body) else {
                return Some(0.0);
            };
            movers.push((body, travel(side, jaw.position())));
        }
        crate::physics::first_touch(world, &movers, &[gripper], shift_of, margin_mm)
    }

    /// Puts the jaws where a closing that touched nothing leaves them after the gripper
    /// went from `from` to `to` and they closed `closed_mm` more: tracking the drive's
    /// stroke, at the gripper's velocity `gripper_mm_s` plus the closing speed
    /// `closing_mm_s`.
    ///
    /// A jaw follows its drive's target as a critically damped spring: the stiffness of
    /// [`STALL_TRAVEL_MM`] on the effective mass gives a rate sqrt(k / m) above 700 per s
    /// for grip forces from 10 N (1700 at the default 300 N), so 20 ms after the closing
    /// starts the jaw is on its moving target, at its speed, to within 1e-6 of the
    /// start's transient.
    pub(crate) fn place_closing(
        &mut self,
        world: &mut PhysicsWorld,
        (from, to): (Pose, Pose),
        closed_mm: f64,
        (gripper_mm_s, closing_mm_s): (Vec3, f64),
    ) {
        for &(side, body, _) in &self.jaws {
            if let Some(b) = world.bodies.get_mut(body) {
                let mut rel = from.inv_mul(b.position());
                rel.translation.x -= side * closed_mm as f32;
                let v =
                    gripper_mm_s + to.rotation * Vec3::new(-side * closing_mm_s as f32, 0.0, 0.0);
                b.set_position(to * rel, true);
                b.set_linvel(v, true);
                b.set_angvel(Vec3::ZERO, true);
                self.max_speed_mm_s = self.max_speed_mm_s.max(f64::from(v.length()));
            }
        }
    }

    /// Carries the jaws with the gripper from its pose `from` to `to` at their present
    /// opening, at rest, as a move that touched nothing and ended at rest leaves them;
    /// `speed_mm_s` is the move's fastest speed, which the jaws then had.
    pub(crate) fn carry(
        &mut self,
        world: &mut PhysicsWorld,
        (from, to): (Pose, Pose),
        speed_mm_s: f64,
    ) {
        for &(_, body, _) in &self.jaws {
            if let Some(b) = world.bodies.get_mut(body) {
                let at = to * from.inv_mul(b.position());
                b.set_position(at, true);
                b.set_linvel(Vec3::ZERO, true);
                b.set_angvel(Vec3::ZERO, true);
            }
        }
        self.max_speed_mm_s = self.max_speed_mm_s.max(speed_mm_s);
    }

    /// The jaws' bodies.
    pub(crate) fn bodies(&self) -> Vec<RigidBodyHandle> {
        self.jaws.iter().map(|j| j.1).collect()
    }

    /// The jaws' parameters.
    pub(crate) fn params(&self) -> &Jaws {
        &self.params
    }

    /// The fastest jaw speed seen, mm/s.
    pub(crate) fn max_speed_mm_s(&self) -> f64 {
        self.max_speed_mm_s
    }

    /// Takes the jaws out of the world (the gripper then holds the peg by a joint).
    pub(crate) fn remove(self, world: &mut PhysicsWorld) {
        for (_, body, _) in self.jaws {
            world.remove_body(body);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 25 mm square peg 40 mm long standing on the origin, the open jaws on a gripper
    /// `dx_mm` off its axis, 60 mm above the grasp (the gripper frame 10 mm below the top).
    fn peg_and_open_jaws(dx_mm: f32) -> (PhysicsWorld, RigidBodyHandle, JawSet, Pose, Pose) {
        let mut world = PhysicsWorld::new();
        let peg = world.insert_body(RigidBodyBuilder::fixed());
        world.insert_collider(
            ColliderBuilder::cuboid(12.5, 12.5, 20.0).translation(Vec3::new(0.0, 0.0, 20.0)),
            Some(peg),
        );
        let end = Pose::from_translation(Vec3::new(dx_mm, 0.0, 30.0));
        let start = Pose::from_translation(Vec3::new(dx_mm, 0.0, 90.0));
        let gripper = world.insert_body(RigidBodyBuilder::kinematic_position_based().pose(start));
        let jaws = JawSet::attach(&mut world, gripper, start, Jaws::default(), 0.6, 0.0)
            .expect("the default jaws");
        (world, gripper, jaws, start, end)
    }

    #[test]
    fn open_jaws_coast_down_only_a_path_that_clears_the_peg() {
        // Open by 44 mm, the pads' inner faces pass the 25 mm peg 9.5 mm off each face
        // when centred; 8 mm off the axis one passes 1.5 mm off (inside the 2 mm margin)
        // and 15 mm off it lands on the peg's top.
        for (dx_mm, clear) in [(0.0, true), (5.0, true), (8.0, false), (15.0, false)] {
            let (world, gripper, jaws, start, end) = peg_and_open_jaws(dx_mm);
            let still = |_: RigidBodyHandle| Vec3::ZERO;
            assert_eq!(
                jaws.path_clear(&world, gripper, (start, end), &still, 2.0),
                clear,
                "{dx_mm} mm off the axis"
            );
        }
    }

    #[test]
    fn a_coasted_peg_is_swept_where_its_body_is_not_where_its_collider_was() {
        // Cause: a coast moves bodies without a step, and a collider's pose is brought up
        // to date only by a step, so the jaws' sweep met the pegs where the last step had
        // left them (50 mm behind after the approach's 1 s coast on the belt).
        let (mut world, gripper, jaws, start, end) = peg_and_open_jaws(15.0);
        let still = |_: RigidBodyHandle| Vec3::ZERO;
        assert!(!jaws.path_clear(&world, gripper, (start, end), &still, 2.0));
        let peg = world
            .bodies
            .iter()
            .find(|(_, b)| b.is_fixed())
            .map(|(h, _)| h)
            .expect("the peg");
        // The peg rides 15 mm on under the jaws' axis, as a coast would move it.
        world.bodies[peg].set_translation(Vec3::new(15.0, 0.0, 0.0), false);
        assert!(jaws.path_clear(&world, gripper, (start, end), &still, 2.0));
    }

    #[test]
    fn carried_jaws_keep_their_opening_on_the_gripper() {
        let (mut world, _, mut jaws, start, end) = peg_and_open_jaws(0.0);
        let before: Vec<Pose> = jaws
            .bodies()
            .iter()
            .map(|b| start.inv_mul(world.bodies[*b].position()))
            .collect();
        jaws.carry(&mut world, (start, end), 120.0);
        for (b, rel) in jaws.bodies().iter().zip(before) {
            let body = &world.bodies[*b];
            let now = end.inv_mul(body.position());
            assert!((now.translation - rel.translation).length() < 1e-4);
            assert_eq!(body.linvel(), Vec3::ZERO);
        }
        assert_eq!(jaws.max_speed_mm_s(), 120.0);
    }
}
