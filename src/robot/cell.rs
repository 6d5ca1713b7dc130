//! The physics of one assembly: a female block on the table, a peg, and the gripper that
//! holds it through the compliant wrist.
//!
//! Only the block being assembled and the table take part (the other blocks and the
//! conveyor are far from the peg and would only cost broad-phase time). The block and peg
//! colliders and the integration parameters are the cell's (`crate::physics`).
//!
//! The wrist is a remote-centre compliance: a kinematic gripper body joined to the peg by
//! a 6-axis joint whose axes are all force-based position motors (springs and dampers),
//! with the compliance centre at the peg tip. Springs at the tip let a lateral contact
//! force shift the peg without turning it, and a wall's moment turn it about its tip,
//! which is what makes a chamfer guide the peg in.

use super::error::{Result, RobotError};
use crate::physics::round_hole::{self, RoundHole};
use crate::physics::{GRAVITY_MM_S2, integration_parameters, peg_colliders};
use crate::scene::parts::block_parts;
use crate::scene::{Block, Scene};
use crate::shape::Class;
use crate::shape::Shape;
use glam::{Quat, Vec3};
use rapier3d::prelude::*;

/// Lateral stiffness of the wrist at the compliance centre, N/mm.
pub const LATERAL_STIFFNESS_N_MM: f32 = 2.0;
/// Axial stiffness of the wrist, N/mm.
pub const AXIAL_STIFFNESS_N_MM: f32 = 5.0;
/// Bending and twisting stiffness of the wrist about the compliance centre, N mm/rad.
pub const ANGULAR_STIFFNESS_NMM_RAD: f32 = 2000.0;

/// The physics step of the assembly cell, s.
pub const ASSEMBLY_DT_S: f64 = 2e-3;

/// The cell's integration parameters (`crate::physics`), with a 2 ms step and a 0.02 mm
/// contact range.
///
/// Measured on the insertion tests (`tests/robot/insert.rs`): at 2 ms every peak
/// penetration stays under 0.04 mm; at 2.4 ms a radiused square overlapped a wall by
/// 0.17 mm. A 0.02 mm contact range (the conveyor's is 0.2 mm) is ten times a step's
/// travel at the controller's speeds, and it lets the clearance filter drop every wall
/// that is more than 0.02 mm from the peg, which at 0.1 mm clearance is most of them.
pub fn assembly_integration_parameters() -> IntegrationParameters {
    IntegrationParameters {
        dt: ASSEMBLY_DT_S as f32,
        normalized_prediction_distance: 2e-5,
        ..integration_parameters()
    }
}

/// Friction of the block surfaces (the cell's value, `crate::physics`).
const BLOCK_FRICTION: f32 = 0.3;

/// The frame of a hole: origin on the hole's area centroid in the plane of the block
/// top, z up, x and y along the block sides.
#[derive(Clone, Copy, Debug)]
pub struct HoleFrame {
    /// Origin, mm (world).
    pub origin_mm: Vec3,
    /// Orientation (a turn about z by the block's yaw).
    pub rotation: Quat,
    /// Depth of the hole below the top, mm.
    pub depth_mm: f64,
    /// Depth of the chamfer below the top (0 without one), mm.
    pub chamfer_depth_mm: f64,
    /// Width of the chamfer at the mouth (0 without one), mm.
    pub chamfer_width_mm: f64,
}

impl HoleFrame {
    /// A world point in the hole frame, mm.
    pub fn to_local(&self, p: Vec3) -> Vec3 {
        self.rotation.inverse() * (p - self.origin_mm)
    }

    /// A hole-frame point in the world, mm.
    pub fn to_world(&self, p: Vec3) -> Vec3 {
        self.origin_mm + self.rotation * p
    }
}

/// The assembly world.
pub struct AssemblyCell {
    /// The rapier world.
    pub world: PhysicsWorld,
    /// The peg body.
    pub peg: RigidBodyHandle,
    /// The kinematic gripper body (its pose is the commanded compliance-centre pose).
    pub gripper: RigidBodyHandle,
    /// The wrist joint.
    pub wrist: ImpulseJointHandle,
    /// The hole.
    pub hole: HoleFrame,
    /// The peg's cross-section.
    pub peg_shape: Shape,
    /// The peg's length, mm.
    pub peg_length_mm: f64,
    /// The peg's mass, kg.
    pub peg_mass_kg: f64,
    /// Skips the narrow phase of peg/block pairs that provably cannot touch.
    filter: ClearanceFilter,
}

/// A supporting plane of a convex block piece in the piece's frame: points `p` with
/// `normal · p > offset_mm` lie outside the piece.
#[derive(Clone, Copy, Debug)]
struct FacePlane {
    normal: Vec3,
    offset_mm: f32,
}

/// What the filter knows of one convex block piece (its own frame).
#[derive(Clone, Debug)]
struct PieceBound {
    /// Supporting planes, the hole-facing ones first (they separate most often).
    planes: Vec<FacePlane>,
    /// The hull's vertices.
    points: Vec<Vec3>,
    /// Their mean.
    centre: Vec3,
    /// Whether the piece's face to the hole runs along a block side (a straight wall of
    /// a square outline, not a sector of a round part).
    straight: bool,
    /// Height of its top, mm.
    top_mm: f32,
}

/// The filter's block pieces by their colliders: a slot a collider index, since the
/// filter looks two up for every pair the broad phase reports, every step.
#[derive(Clone, Debug, Default)]
struct Pieces(Vec<Option<(ColliderHandle, PieceBound)>>);

impl Pieces {
    fn insert(&mut self, handle: ColliderHandle, bound: PieceBound) {
        let i = handle.into_raw_parts().0 as usize;
        if self.0.len() <= i {
            self.0.resize(i + 1, None);
        }
        self.0[i] = Some((handle, bound));
    }

    fn get(&self, handle: ColliderHandle) -> Option<&PieceBound> {
        match self.0.get(handle.into_raw_parts().0 as usize) {
            Some(Some((h, bound))) if *h == handle => Some(bound),
            _ => None,
        }
    }

    #[cfg(test)]
    fn iter(&self) -> impl Iterator<Item = (ColliderHandle, &PieceBound)> {
        self.0.iter().flatten().map(|(h, b)| (*h, b))
    }
}

/// A contact-pair filter that spares the narrow phase the block pieces the peg cannot
/// reach this step.
///
/// A peg in a hole lies within the AABBs of all the hole's convex pieces, so rapier would
/// run GJK on every one of them each step. A plane that supports a convex piece with the
/// whole peg farther than the contact range beyond it proves a gap wider than that range,
/// and rapier would have produced no contact for the pair: skipping it changes no
/// contact, only the time spent.
#[derive(Clone, Debug, Default)]
struct ClearanceFilter {
    pieces: Pieces,
    /// Gaps wider than this are skipped: the contact range plus a float-rounding margin, mm.
    reach_mm: f32,
    /// The cylinder of a radiused-square peg, which stands for its rounded corner only:
    /// inside the hole the L of boxes touches the straight walls on the same lines, so
    /// its pairs with the straight walls' pieces would only repeat their contacts (above
    /// the hole it keeps them: its face may rest on their tops).
    corner_part: Option<ColliderHandle>,
}

impl ClearanceFilter {
    /// The bound of a convex-hull collider: a supporting plane along each face normal,
    /// and one along its horizontal part (a sloping face's own plane, extended
    /// downwards, cuts the hole; a chamfered wall's piece has that plane in its wall).
    fn bound_of(collider: &Collider, hole_centre: Vec3) -> Option<PieceBound> {
        let poly = collider.shape().as_convex_polyhedron()?;
        let points = poly.points().to_vec();
        let mut normals: Vec<Vec3> = Vec::new();
        for f in poly.faces() {
            let horizontal = Vec3::new(f.normal.x, f.normal.y, 0.0).normalize_or_zero();
            for n in [horizontal, f.normal] {
                if n != Vec3::ZERO && normals.iter().all(|m| m.dot(n) < 1.0 - 1e-6) {
                    normals.push(n);
                }
            }
        }
        normals.sort_by(|a, b| a.z.abs().total_cmp(&b.z.abs()));
        let support = |n: Vec3| {
            points
                .iter()
                .map(|p| n.dot(*p))
                .fold(f32::NEG_INFINITY, f32::max)
        };
        let planes: Vec<FacePlane> = normals
            .into_iter()
            .map(|normal| FacePlane {
                normal,
                offset_mm: support(normal),
            })
            .collect();
        let centre = points.iter().copied().sum::<Vec3>() / points.len().max(1) as f32;
        // The face to the hole: the horizontal normal most nearly towards the hole axis.
        let inward = (hole_centre - centre).with_z(0.0).normalize_or_zero();
        let straight = inward != Vec3::ZERO
            && planes
                .iter()
                .filter(|pl| pl.normal.z.abs() < 1e-4)
                .max_by(|a, b| a.normal.dot(inward).total_cmp(&b.normal.dot(inward)))
                .is_some_and(|pl| pl.normal.x.abs() > 0.9999 || pl.normal.y.abs() > 0.9999);
        let top_mm = points.iter().map(|p| p.z).fold(f32::NEG_INFINITY, f32::max);
        Some(PieceBound {
            planes,
            points,
            centre,
            straight,
            top_mm,
        })
    }

    /// Whether `other` reaches more than 1 mm below the top of `piece` (it is in the hole:
    /// the piece's top face is out of its reach).
    fn below_top(&self, bound: &PieceBound, piece: &Collider, other: &Collider) -> bool {
        Reach::of(other.shape()).is_some_and(|reach| {
            let at = piece.position().inv_mul(other.position());
            reach.lowest_along(&at, Vec3::Z) < bound.top_mm - 1.0
        })
    }

    /// Whether a plane supporting `piece` proves it more than `reach_mm` from `other`.
    fn separated(&self, bound: &PieceBound, piece: &Collider, other: &Collider) -> bool {
        let Some(reach) = Reach::of(other.shape()) else {
            return false;
        };
        let at = piece.position().inv_mul(other.position());
        let gap = |n: Vec3, offset: f32| reach.lowest_along(&at, n) - offset;
        if bound
            .planes
            .iter()
            .any(|pl| gap(pl.normal, pl.offset_mm) > self.reach_mm)
        {
            return true;
        }
        // The plane square to the line from the peg to the piece: it separates pieces
        // beside the peg whose own face planes, extended, the peg crosses.
        let d = bound.centre - at.translation;
        [Vec3::new(d.x, d.y, 0.0), d].into_iter().any(|d| {
            let n = -d.normalize_or_zero();
            n != Vec3::ZERO && {
                let offset = bound
                    .points
                    .iter()
                    .map(|p| n.dot(*p))
                    .fold(f32::NEG_INFINITY, f32::max);
                gap(n, offset) > self.reach_mm
            }
        })
    }
}

/// A peg part's extent along a direction, in closed form for the primitive parts.
enum Reach<'a> {
    Cuboid(Vec3),
    /// Radius and half-height (parry cylinders run along y).
    Cylinder(f32, f32),
    Other(&'a dyn rapier3d::parry::shape::SupportMap),
}

impl<'a> Reach<'a> {
    fn of(shape: &'a dyn rapier3d::parry::shape::Shape) -> Option<Reach<'a>> {
        if let Some(c) = shape.as_cuboid() {
            Some(Reach::Cuboid(c.half_extents))
        } else if let Some(c) = shape.as_cylinder() {
            Some(Reach::Cylinder(c.radius, c.half_height))
        } else {
            shape.as_support_map().map(Reach::Other)
        }
    }

    /// The least `n · p` over the part's points `p` at pose `at` (`n` a unit vector).
    fn lowest_along(&self, at: &Pose, n: Vec3) -> f32 {
        let local = at.rotation.inverse() * n;
        let centre = n.dot(at.translation);
        match self {
            Reach::Cuboid(e) => centre - (local.abs() * *e).element_sum(),
            Reach::Cylinder(r, hh) => {
                let along = local.y.abs();
                centre - (r * (1.0 - along * along).max(0.0).sqrt() + hh * along)
            }
            Reach::Other(s) => n.dot(s.support_point(at, -n)),
        }
    }
}

impl PhysicsHooks for ClearanceFilter {
    fn filter_contact_pair(&self, context: &PairFilterContext) -> Option<SolverFlags> {
        let pair = [
            (context.collider1, context.collider2),
            (context.collider2, context.collider1),
        ];
        for (piece, other) in pair {
            let (Some(bound), Some(p), Some(o)) = (
                self.pieces.get(piece),
                context.colliders.get(piece),
                context.colliders.get(other),
            ) else {
                continue;
            };
            if self.separated(bound, p, o) {
                return None;
            }
            if Some(other) == self.corner_part && bound.straight && self.below_top(bound, p, o) {
                return None;
            }
        }
        Some(SolverFlags::default())
    }
}

impl AssemblyCell {
    /// Builds the table, `block` and a peg of `peg_shape` held by the gripper at
    /// `gripper_pose` (the compliance centre), the peg sitting in the fingers turned by
    /// `grasp_error` (a rotation about the tip in the gripper frame).
    pub fn new(
        scene: &Scene,
        block: &Block,
        peg_shape: Shape,
        gripper_pose: Pose,
        grasp_error: Quat,
    ) -> Result<AssemblyCell> {
        let mut world = PhysicsWorld::new();
        world.gravity = Vec3::new(0.0, 0.0, -GRAVITY_MM_S2);
        world.integration_parameters = assembly_integration_parameters();

        // A table patch under the block (the table's friction); large enough for a peg that
        // misses the block to land on.
        world.insert_collider(
            ColliderBuilder::cuboid(150.0, 150.0, 15.0)
                .translation(Vec3::new(
                    block.centre_xy_mm[0].0 as f32,
                    block.centre_xy_mm[1].0 as f32,
                    -15.0,
                ))
                .friction(0.6),
            None,
        );

        let parts = block_parts(scene, block);
        let centre = Vec3::new(
            block.centre_xy_mm[0].0 as f32,
            block.centre_xy_mm[1].0 as f32,
            0.0,
        );
        let rot = Quat::from_rotation_z(block.yaw_deg.0.to_radians() as f32);
        let body = world.insert_body(RigidBodyBuilder::fixed().pose(Pose::from_parts(centre, rot)));
        let params = &world.integration_parameters;
        let mut filter = ClearanceFilter {
            pieces: Pieces::default(),
            reach_mm: params.normalized_prediction_distance * params.length_unit + 1e-3,
            corner_part: None,
        };
        let hole_shape = scene.hole_shape(block);
        if hole_shape.class == Class::Circle {
            // The exact round hole (see `crate::physics::round_hole`): as convex sectors it
            // is a polygon, and slow.
            let round = RoundHole {
                radius_mm: (hole_shape.size_mm / 2.0) as f32,
                floor_z_mm: parts.floor_z_mm as f32,
                chamfer_z_mm: parts.chamfer_z_mm as f32,
                top_z_mm: parts.top_z_mm as f32,
                mouth_radius_mm: (scene
                    .block_geometry
                    .mouth_mm(hole_shape.size_mm, block.chamfer)
                    / 2.0) as f32,
                half_side_mm: parts.half_side_mm as f32,
            };
            world.narrow_phase = round_hole::narrow_phase();
            world.insert_collider(
                ColliderBuilder::new(SharedShape::new(round)).friction(BLOCK_FRICTION),
                Some(body),
            );
        } else {
            for piece in &parts.pieces {
                let pts: Vec<Vec3> = piece
                    .iter()
                    .map(|p| Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32))
                    .collect();
                let collider = ColliderBuilder::convex_hull(&pts)
                    .ok_or_else(|| RobotError::Scene("a female-block piece is degenerate".into()))?
                    .friction(BLOCK_FRICTION)
                    .active_hooks(ActiveHooks::FILTER_CONTACT_PAIRS)
                    .build();
                // The block frame's origin is the centre of the hole's bounding square.
                let bound = ClearanceFilter::bound_of(&collider, Vec3::ZERO);
                let handle = world.insert_collider(collider, Some(body));
                if let Some(b) = bound {
                    filter.pieces.insert(handle, b);
                }
            }
        }
        // The exact centroid: the circumscribed polygon's differs by far less than the
        // clearance.
        let g_hole = hole_shape.centroid_mm();
        let origin =
            centre + rot * Vec3::new(g_hole[0] as f32, g_hole[1] as f32, parts.top_z_mm as f32);
        let hole = HoleFrame {
            origin_mm: origin,
            rotation: rot,
            depth_mm: parts.top_z_mm - parts.floor_z_mm,
            chamfer_depth_mm: parts.top_z_mm - parts.chamfer_z_mm,
            chamfer_width_mm: if block.chamfer {
                scene.block_geometry.chamfer_width_mm.0
            } else {
                0.0
            },
        };

        let length = scene.pegs.length_mm.0;
        let mass = (scene.pegs.density_kg_mm3.0 * peg_shape.area_mm2() * length) as f32;
        let (s, l) = (peg_shape.size_mm as f32, length as f32);
        let ixx = mass * (s * s + l * l) / 12.0;
        let tip_local = Vec3::new(0.0, 0.0, -l / 2.0);
        // Joint rest: gripper * frame1 = peg * frame2, with frame1 the identity.
        let frame2 = Pose::from_parts(tip_local, grasp_error.inverse());
        let peg_pose = gripper_pose * frame2.inverse();
        let peg = world.insert_body(
            RigidBodyBuilder::dynamic()
                .pose(peg_pose)
                .additional_mass_properties(MassProperties::new(
                    Vec3::ZERO,
                    mass,
                    Vec3::new(ixx, ixx, mass * s * s / 6.0),
                ))
                .can_sleep(false),
        );
        for c in peg_colliders(&peg_shape, length) {
            let c = c
                .density(0.0)
                .friction(scene.pegs.friction.0 as f32)
                .build();
            let round = c.shape().as_cylinder().is_some();
            let handle = world.insert_collider(c, Some(peg));
            if round && peg_shape.class == Class::RadiusedSquare {
                filter.corner_part = Some(handle);
            }
        }
        let gripper = world.insert_body(
            RigidBodyBuilder::kinematic_position_based()
                .pose(gripper_pose)
                .can_sleep(false),
        );

        // Critically damped springs (in mN, mN mm): c = 2 sqrt(k m) with the peg's mass
        // and its inertia about the tip.
        let i_tip = ixx + mass * (l / 2.0) * (l / 2.0);
        let k_lat = LATERAL_STIFFNESS_N_MM * 1e3;
        let k_ax = AXIAL_STIFFNESS_N_MM * 1e3;
        let k_ang = ANGULAR_STIFFNESS_NMM_RAD * 1e3;
        let c = |k: f32, m: f32| 2.0 * (k * m).sqrt();
        let mut joint = GenericJointBuilder::new(JointAxesMask::empty())
            .local_frame1(Pose::IDENTITY)
            .local_frame2(frame2)
            .contacts_enabled(false);
        for (axis, k, m) in [
            (JointAxis::LinX, k_lat, mass),
            (JointAxis::LinY, k_lat, mass),
            (JointAxis::LinZ, k_ax, mass),
            (JointAxis::AngX, k_ang, i_tip),
            (JointAxis::AngY, k_ang, i_tip),
            (JointAxis::AngZ, k_ang, ixx),
        ] {
            joint = joint.motor_model(axis, MotorModel::ForceBased).set_motor(
                axis,
                0.0,
                0.0,
                k,
                c(k, m),
            );
        }
        let wrist = world.insert_impulse_joint(gripper, peg, joint.build());

        Ok(AssemblyCell {
            world,
            peg,
            gripper,
            wrist,
            hole,
            peg_shape,
            peg_length_mm: length,
            peg_mass_kg: f64::from(mass),
            filter,
        })
    }

    /// Opens the gripper: the wrist no longer holds the peg.
    pub fn release(&mut self) {
        if let Some(j) = self.world.impulse_joints.get_mut(self.wrist, true) {
            j.data.set_enabled(false);
        }
    }

    /// Advances one physics step ([`ASSEMBLY_DT_S`]) with the gripper moving to `next` by its end.
    pub fn step(&mut self, next: Pose) {
        if let Some(g) = self.world.bodies.get_mut(self.gripper) {
            g.set_next_kinematic_position(next);
        }
        self.world.step_with_events(&self.filter, &());
    }

    /// The peg's pose.
    pub fn peg_pose(&self) -> Pose {
        self.world
            .bodies
            .get(self.peg)
            .map(|b| *b.position())
            .unwrap_or(Pose::IDENTITY)
    }

    /// The peg tip (centre of its bottom face), world, mm.
    pub fn peg_tip_mm(&self) -> Vec3 {
        self.peg_pose()
            .transform_point(Vec3::new(0.0, 0.0, -(self.peg_length_mm / 2.0) as f32))
    }

    /// The peg's linear and angular velocity (mm/s, rad/s).
    pub fn peg_velocity(&self) -> (Vec3, Vec3) {
        self.world
            .bodies
            .get(self.peg)
            .map(|b| (b.linvel(), b.angvel()))
            .unwrap_or((Vec3::ZERO, Vec3::ZERO))
    }

    /// The deepest overlap of any two touching shapes, mm.
    ///
    /// Manifold points deeper than 0.02 mm are measured again with an exact contact
    /// query on the shapes at their current poses: a manifold point can be stale or
    /// mis-clipped (one reported 23 mm on the outer face of a wall piece 10 mm from the
    /// peg, for one step), which is no overlap of the bodies. The round hole's contacts
    /// are measured on its exact surfaces each step, so its depths stand as reported.
    pub fn max_penetration_mm(&self) -> f64 {
        let mut deepest = 0.0f32;
        for pair in self.world.narrow_phase.contact_pairs() {
            let reported = pair
                .manifolds()
                .iter()
                .flat_map(|m| m.points.iter())
                .fold(0.0f32, |d, p| d.max(-p.dist));
            if reported <= 0.02 {
                deepest = deepest.max(reported);
                continue;
            }
            let (Some(c1), Some(c2)) = (
                self.world.colliders.get(pair.collider1),
                self.world.colliders.get(pair.collider2),
            ) else {
                continue;
            };
            let exact = rapier3d::parry::query::contact(
                c1.position(),
                c1.shape(),
                c2.position(),
                c2.shape(),
                0.0,
            );
            let overlap = match exact {
                Ok(Some(c)) => (-c.dist).max(0.0),
                Ok(None) => 0.0,
                // No exact query for this pair of shapes: keep the reported depth.
                Err(_) => reported,
            };
            deepest = deepest.max(overlap);
        }
        f64::from(deepest)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The filter's one claim: a pair it proves apart is farther apart than the contact
    /// range, by parry's exact distance. Peg poses over and in every block of the default
    /// scene: lateral errors up to 3 mm, tilts up to 3 degrees, from 3 mm above the top
    /// to 30 mm deep.
    #[test]
    fn every_pair_the_filter_skips_is_out_of_contact_range() {
        let scene = Scene::default();
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let (mut skipped, mut checked) = (0usize, 0usize);
        for block in &scene.blocks {
            let peg_shape = scene
                .pegs
                .items
                .iter()
                .find(|p| p.class == block.class)
                .map(|p| p.shape())
                .expect("a peg per class");
            let probe = AssemblyCell::new(&scene, block, peg_shape, Pose::IDENTITY, Quat::IDENTITY)
                .expect("cell");
            let hole = probe.hole;
            for _ in 0..60 {
                let lateral = Vec3::new(
                    rng.random_range(-3.0..3.0),
                    rng.random_range(-3.0..3.0),
                    0.0,
                );
                let tip_z = rng.random_range(-30.0..3.0);
                let tilt = Quat::from_rotation_x(rng.random_range(-3f32..3.0).to_radians())
                    * Quat::from_rotation_y(rng.random_range(-3f32..3.0).to_radians());
                let rot = hole.rotation * tilt;
                let tip = hole.to_world(lateral + Vec3::Z * tip_z);
                // The gripper holds the peg by its tip: this places the tip at `tip`.
                let cell = AssemblyCell::new(
                    &scene,
                    block,
                    peg_shape,
                    Pose::from_parts(tip, rot),
                    Quat::IDENTITY,
                )
                .expect("cell");
                let filter = &cell.filter;
                let peg_colliders: Vec<_> = cell
                    .world
                    .bodies
                    .get(cell.peg)
                    .map(|b| b.colliders().to_vec())
                    .unwrap_or_default();
                for (handle, bound) in filter.pieces.iter() {
                    let piece = &cell.world.colliders[handle];
                    for &ph in &peg_colliders {
                        let peg = &cell.world.colliders[ph];
                        checked += 1;
                        if !filter.separated(bound, piece, peg) {
                            continue;
                        }
                        skipped += 1;
                        let d = rapier3d::parry::query::distance(
                            piece.position(),
                            piece.shape(),
                            peg.position(),
                            peg.shape(),
                        )
                        .expect("convex pairs have a distance")
                        .distance;
                        assert!(
                            d > filter.reach_mm - 1e-3,
                            "{} block: a skipped pair is {d} mm apart",
                            block.class
                        );
                    }
                }
            }
        }
        // The filter must also do its job: most pairs are out of range.
        assert!(skipped * 2 > checked, "{skipped} of {checked} skipped");
    }
}
