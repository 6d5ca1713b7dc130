//! The rigid-body world of the cell (rapier3d), built from a [`Scene`].
//!
//! Units are mm, kg and s throughout (forces in mN). The integration parameters follow
//! `docs/engine-facts.md`: they are the ones that kept 0.1 mm-clearance contacts
//! from penetrating or stalling; the defaults (tuned for metres) do not.

#![warn(missing_docs)]

pub mod round_hole;

use crate::scene::parts::block_parts;
use crate::scene::snapshot::{BodyKind, BodyPose, Snapshot};
use crate::scene::{Scene, Surface};
use crate::shape::{Class, Shape};
/// What can go wrong in the physics of the cell: a scene it cannot build, a peg it does
/// not have, pegs that do not settle.
#[derive(Debug, thiserror::Error)]
pub enum PhysicsError {
    /// The scene cannot be built as bodies (its text says why).
    #[error("{0}")]
    Scene(&'static str),
    /// The pegs do not fit apart on the belt.
    #[error("cannot place {pegs} pegs apart on the belt")]
    NoRoom {
        /// How many pegs were to be placed.
        pegs: usize,
    },
    /// A peg index past the scene's pegs.
    #[error("no peg {0} in the world")]
    NoSuchPeg(usize),
    /// The pegs still moved when the time ran out.
    #[error("the pegs did not come to rest within {max_time_s} s")]
    Unsettled {
        /// The simulated time allowed, s.
        max_time_s: f64,
    },
}

/// The physics' results.
pub type Result<T> = std::result::Result<T, PhysicsError>;
use glam::{Quat, Vec3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rapier3d::prelude::*;

/// Gravity along -z, mm/s^2.
pub const GRAVITY_MM_S2: f32 = 9810.0;

/// Consecutive steady steps after which [`World::coast`] may stand in for stepping: 50 ms,
/// more than twice the 20 calm steps of [`World::settle`], so that a landing's last bounce
/// (about 10 ms after a 0.5 mm drop) is over.
pub const STEADY_STEPS: usize = 50;
/// The largest speed of a peg relative to the belt surface, mm/s, and its largest turn
/// rate, rad/s, that count as steady for coasting: a peg riding the belt holds about
/// 0.05 mm/s and 1e-6 rad/s (measured), one landing or being pushed many times more.
const STEADY_SPEED_MM_S: f32 = 0.2;
const STEADY_TURN_RAD_S: f32 = 1e-3;
/// The largest spread of a steady peg's per-step displacement over the window, mm: the
/// positions' f32 rounding is 8e-6 mm near 100 mm.
const STEADY_SPREAD_MM: f32 = 1e-4;

/// A peg as the world tracks it.
#[derive(Clone, Copy, Debug)]
struct Peg {
    body: RigidBodyHandle,
    shape: Shape,
    length_mm: f64,
}

/// Makes the belt collider's contacts move its touching parts at the belt speed.
struct BeltHooks {
    belt: ColliderHandle,
    speed_mm_s: f32,
}

impl PhysicsHooks for BeltHooks {
    fn modify_solver_contacts(&self, context: &mut ContactModificationContext) {
        // The tangent velocity is a relative surface velocity of the pair, so its sign
        // depends on which side of the pair the belt is (checked by tests/physics/settling.rs).
        let sign = if context.collider1 == self.belt {
            1.0
        } else if context.collider2 == self.belt {
            -1.0
        } else {
            return;
        };
        if let Some(rigid) = context.rigid_mut() {
            for c in rigid.solver_contacts.iter_mut() {
                c.tangent_velocity = Vec3::new(sign * self.speed_mm_s, 0.0, 0.0);
            }
        }
    }
}

/// The colliders of a peg in its body frame (origin at the area centroid, mid-height).
///
/// Primitive shapes rather than convex hulls: a hull of a many-sided prism rested on the
/// belt with a persistent creep of about 1 mm/s, the cylinder and boxes do not. The
/// radiused square is the union of an L of two boxes and a cylinder of radius h at the
/// bounding-square centre (exact, since its rounded corner has radius h = side / 2); the
/// pieces overlap, so the colliders carry no mass and the body gets it explicitly.
pub fn peg_colliders(shape: &Shape, length_mm: f64) -> Vec<ColliderBuilder> {
    let g = shape.centroid_mm();
    let h = (shape.size_mm / 2.0) as f32;
    let hl = (length_mm / 2.0) as f32;
    let off = Vec3::new(-g[0] as f32, -g[1] as f32, 0.0);
    // parry cylinders run along y: turn them to run along z.
    let upright = Quat::from_rotation_x(std::f32::consts::FRAC_PI_2);
    let cylinder =
        |r: f32, at: Vec3| ColliderBuilder::cylinder(hl, r).position(Pose::from_parts(at, upright));
    match shape.class {
        Class::Circle => vec![cylinder(h, off)],
        Class::Square => vec![ColliderBuilder::cuboid(h, h, hl).translation(off)],
        Class::RadiusedSquare => vec![
            ColliderBuilder::cuboid(h, h / 2.0, hl)
                .translation(off + Vec3::new(0.0, -h / 2.0, 0.0)),
            ColliderBuilder::cuboid(h / 2.0, h / 2.0, hl)
                .translation(off + Vec3::new(-h / 2.0, h / 2.0, 0.0)),
            cylinder(h, off),
        ],
    }
}

/// The physics world of the cell: table, conveyor, female blocks and pegs.
pub struct World {
    world: PhysicsWorld,
    hooks: BeltHooks,
    pegs: Vec<Peg>,
    blocks: Vec<BodyPose>,
    belt_surface_z_mm: f32,
    time_s: f64,
    /// The pegs' positions over the last steady steps (oldest first): empty after any
    /// change from outside the stepping, one entry a step while the pegs hold steady.
    steady: std::collections::VecDeque<Vec<Vec3>>,
    /// Bodies of the robot's that move but touch no peg (open jaws on their way down),
    /// which the steadiness leaves out with their joints ([`World::set_bystanders`]).
    bystanders: Vec<RigidBodyHandle>,
    /// Pegs the robot holds off the belt ([`World::set_held`]): the steadiness and a coast
    /// leave them to whoever holds them.
    held: Vec<usize>,
}

/// Where collider `c` is: on its body, where the body is now (a collider's own pose is
/// brought up to date only by a step, and a coast moves bodies without one).
pub fn collider_pose(world: &PhysicsWorld, c: &Collider) -> Pose {
    match c.parent().and_then(|b| world.bodies.get(b)) {
        Some(body) => match c.position_wrt_parent() {
            Some(rel) => *body.position() * *rel,
            None => *body.position(),
        },
        None => *c.position(),
    }
}

/// The least fraction of their straight travels at which the colliders of `movers`
/// (each body with its travel, mm) come within `margin_mm` of a collider of any other
/// body but `ignored`'s (those shifted by `shift_of(body)` over the same time); `None`
/// if none does, 0 if a mover is missing or a pair cannot be cast.
pub fn first_touch(
    world: &PhysicsWorld,
    movers: &[(RigidBodyHandle, Vec3)],
    ignored: &[RigidBodyHandle],
    shift_of: &dyn Fn(RigidBodyHandle) -> Vec3,
    margin_mm: f32,
) -> Option<f32> {
    let skip = |b: Option<RigidBodyHandle>| {
        b.is_some_and(|b| ignored.contains(&b) || movers.iter().any(|m| m.0 == b))
    };
    let options = rapier3d::parry::query::ShapeCastOptions {
        max_time_of_impact: 1.0,
        target_distance: margin_mm,
        stop_at_penetration: true,
        compute_impact_geometry_on_penetration: false,
    };
    let mut first: Option<f32> = None;
    for &(body, way) in movers {
        let Some(mover) = world.bodies.get(body) else {
            return Some(0.0);
        };
        for &c in mover.colliders() {
            let Some(part) = world.colliders.get(c) else {
                return Some(0.0);
            };
            for (_, o) in world.colliders.iter().filter(|(_, o)| !skip(o.parent())) {
                let shift = o.parent().map_or(Vec3::ZERO, shift_of);
                match rapier3d::parry::query::cast_shapes(
                    &collider_pose(world, part),
                    way,
                    part.shape(),
                    &collider_pose(world, o),
                    shift,
                    o.shape(),
                    options,
                ) {
                    Ok(None) => {}
                    Ok(Some(hit)) => {
                        let t = hit.time_of_impact;
                        first = Some(first.map_or(t, |f| f.min(t)));
                    }
                    Err(_) => return Some(0.0),
                }
            }
        }
    }
    first
}

/// The integration parameters for mm-scale contacts (see engine-facts).
pub fn integration_parameters() -> IntegrationParameters {
    IntegrationParameters {
        dt: 1e-3,
        length_unit: 1000.0,
        normalized_allowed_linear_error: 2e-6,
        normalized_prediction_distance: 2e-4,
        normalized_max_corrective_velocity: 0.05,
        contact_recycling: false,
        num_solver_iterations: 8,
        contact_softness: SpringCoefficients::new(2000.0, 1.0),
        static_contact_softness: SpringCoefficients::new(2000.0, 1.0),
        friction_model: FrictionModel::Coulomb,
        ..IntegrationParameters::default()
    }
}

/// Hulls kept per thread: a batch's cycles build the same blocks again and again.
const HULL_CACHE_LEN: usize = 512;

thread_local! {
    /// The convex hulls of the block pieces built so far, by their points' bits.
    static HULLS: std::cell::RefCell<std::collections::HashMap<Vec<u32>, SharedShape>> =
        std::cell::RefCell::new(std::collections::HashMap::new());
}

/// The convex hull of `points` (parry's, the same shape for the same points), from the
/// thread's cache when these very points were hulled before: hulling the blocks' pieces
/// took a tenth of a belt cycle's physics.
fn convex_hull_of(points: &[Vec3]) -> Option<SharedShape> {
    let key: Vec<u32> = points
        .iter()
        .flat_map(|p| [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()])
        .collect();
    if let Some(hull) = HULLS.with(|h| h.borrow().get(&key).cloned()) {
        return Some(hull);
    }
    let hull = SharedShape::convex_hull(points)?;
    HULLS.with(|h| {
        let mut h = h.borrow_mut();
        // A sweep over sizes makes new blocks every cycle: start again rather than grow.
        if h.len() >= HULL_CACHE_LEN {
            h.clear();
        }
        h.insert(key, hull.clone());
    });
    Some(hull)
}

fn quat_z(yaw_rad: f64) -> Quat {
    Quat::from_rotation_z(yaw_rad as f32)
}

fn v3(p: [f64; 3]) -> Vec3 {
    Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32)
}

impl World {
    /// Builds the cell with the scene's pegs placed at random poses (from `seed`) over the
    /// pick zone's belt, dropped from just above it; call [`World::settle`] next.
    pub fn new(scene: &Scene, seed: u64) -> Result<World> {
        let mut world = PhysicsWorld::new();
        world.gravity = Vec3::new(0.0, 0.0, -GRAVITY_MM_S2);
        world.integration_parameters = integration_parameters();

        let t = &scene.table;
        let (tx, ty, tt) = (t.size_mm[0].0, t.size_mm[1].0, t.thickness_mm.0);
        world.insert_collider(
            ColliderBuilder::cuboid((tx / 2.0) as f32, (ty / 2.0) as f32, (tt / 2.0) as f32)
                .translation(Vec3::new(0.0, 0.0, -(tt / 2.0) as f32))
                .friction(0.6),
            None,
        );

        let c = &scene.conveyor;
        let cz = c.height_mm.0;
        let total_w = c.belt_width_mm.0 + 2.0 * c.rail_width_mm.0;
        let centre = Vec3::new(c.centre_mm[0].0 as f32, c.centre_mm[1].0 as f32, 0.0);
        // The belt and its frame as one box; the rails are a separate, fixed box on top
        // of nothing, so only the belt region carries parts.
        let belt = world.insert_collider(
            ColliderBuilder::cuboid(
                (c.length_mm.0 / 2.0) as f32,
                (c.belt_width_mm.0 / 2.0) as f32,
                (cz / 2.0) as f32,
            )
            .translation(centre + Vec3::new(0.0, 0.0, (cz / 2.0) as f32))
            .friction(c.friction.0 as f32)
            .active_hooks(ActiveHooks::MODIFY_SOLVER_CONTACTS),
            None,
        );
        for side in [-1.0f64, 1.0] {
            let y = side * (total_w / 2.0 - c.rail_width_mm.0 / 2.0);
            world.insert_collider(
                ColliderBuilder::cuboid(
                    (c.length_mm.0 / 2.0) as f32,
                    (c.rail_width_mm.0 / 2.0) as f32,
                    (cz / 2.0) as f32,
                )
                .translation(centre + Vec3::new(0.0, y as f32, (cz / 2.0) as f32))
                .friction(0.5),
                None,
            );
        }

        let mut blocks = Vec::new();
        for block in &scene.blocks {
            let parts = block_parts(scene, block);
            let pos = Vec3::new(
                block.centre_xy_mm[0].0 as f32,
                block.centre_xy_mm[1].0 as f32,
                0.0,
            );
            let rot = quat_z(block.yaw_deg.0.to_radians());
            let body =
                world.insert_body(RigidBodyBuilder::fixed().pose(Pose::from_parts(pos, rot)));
            for piece in &parts.pieces {
                let pts: Vec<Vec3> = piece.iter().map(|p| v3(*p)).collect();
                let hull = convex_hull_of(&pts)
                    .ok_or(PhysicsError::Scene("a female-block piece is degenerate"))?;
                world.insert_collider(ColliderBuilder::new(hull).friction(0.3), Some(body));
            }
            blocks.push(BodyPose {
                kind: BodyKind::Block {
                    hole: scene.hole_shape(block),
                    chamfer: block.chamfer,
                },
                position_mm: pos,
                rotation: rot,
                velocity_mm_s: Vec3::ZERO,
            });
        }

        let zone = scene
            .zones
            .iter()
            .find(|z| z.surface == Surface::Conveyor)
            .ok_or(PhysicsError::Scene(
                "the scene has no zone on the conveyor to place pegs in",
            ))?;
        let p = &scene.pegs;
        let length = p.length_mm.0;
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let radii: Vec<f64> = p
            .items
            .iter()
            .map(|i| i.shape().bounding_radius_mm())
            .collect();
        let max_r = radii.iter().cloned().fold(0.0, f64::max);
        let half_y = c.belt_width_mm.0 / 2.0 - max_r - 2.0;
        // Keep the pegs well inside the view: the peg tops are nearer the camera, so the
        // view at the top plane is narrower than at the belt.
        let top_dist = scene.camera.mount_height_mm.0 - cz - length;
        let half_view_x = scene.camera.width_px as f64 / 2.0 / scene.camera.focal_px.0 * top_dist;
        let half_x = (half_view_x - max_r - 12.0).min(c.length_mm.0 / 2.0 - max_r);
        if half_y <= 0.0 || half_x <= 0.0 {
            return Err(PhysicsError::Scene(
                "the belt or the view is too small for the pegs",
            ));
        }
        let mut placed: Vec<(f64, f64, f64)> = Vec::new();
        let mut pegs = Vec::new();
        for (item, r) in p.items.iter().zip(&radii) {
            let mut tries = 0;
            let (x, y) = loop {
                let x = zone.camera_xy_mm[0].0 + rng.random_range(-half_x..half_x);
                let y = c.centre_mm[1].0 + rng.random_range(-half_y..half_y);
                if placed
                    .iter()
                    .all(|(px, py, pr)| (x - px).hypot(y - py) > r + pr + 3.0)
                {
                    break (x, y);
                }
                tries += 1;
                if tries > 10_000 {
                    return Err(PhysicsError::NoRoom {
                        pegs: p.items.len(),
                    });
                }
            };
            placed.push((x, y, *r));
            let yaw = rng.random_range(0.0..std::f64::consts::TAU);
            let shape = item.shape();
            let pos = Vec3::new(x as f32, y as f32, (cz + length / 2.0 + 0.5) as f32);
            let mass = (p.density_kg_mm3.0 * shape.area_mm2() * length) as f32;
            let (s, l) = (shape.size_mm as f32, length as f32);
            // A square prism's inertia stands for all three classes: the difference does
            // not matter for resting and carrying, and the colliders overlap (see below).
            let ixx = mass * (s * s + l * l) / 12.0;
            let body = world.insert_body(
                RigidBodyBuilder::dynamic()
                    .pose(Pose::from_parts(pos, quat_z(yaw)))
                    .additional_mass_properties(MassProperties::new(
                        Vec3::ZERO,
                        mass,
                        Vec3::new(ixx, ixx, mass * s * s / 6.0),
                    ))
                    .can_sleep(false)
                    .linear_damping(1.0)
                    .angular_damping(2.0),
            );
            for collider in peg_colliders(&shape, length) {
                world.insert_collider(
                    collider.density(0.0).friction(p.friction.0 as f32),
                    Some(body),
                );
            }
            pegs.push(Peg {
                body,
                shape,
                length_mm: length,
            });
        }

        Ok(World {
            world,
            hooks: BeltHooks {
                belt,
                speed_mm_s: c.speed_mm_s.0 as f32,
            },
            pegs,
            blocks,
            belt_surface_z_mm: cz as f32,
            time_s: 0.0,
            steady: std::collections::VecDeque::new(),
            bystanders: Vec::new(),
            held: Vec::new(),
        })
    }

    /// Advances the simulation by one step (1 ms).
    pub fn step(&mut self) {
        self.world.step_with_events(&self.hooks, &());
        self.time_s += f64::from(self.world.integration_parameters.dt);
        self.track_steadiness();
    }

    /// Records the pegs' positions while every peg moves steadily with the belt surface
    /// and nothing else in the world moves with it (no joint, no dynamic body but the
    /// pegs, no kinematic body with colliders, bystanders aside); forgets them otherwise.
    fn track_steadiness(&mut self) {
        let belt = Vec3::new(self.hooks.speed_mm_s, 0.0, 0.0);
        let w = &self.world;
        let held = |h: RigidBodyHandle| {
            self.held
                .iter()
                .any(|&i| self.pegs.get(i).is_some_and(|p| p.body == h))
        };
        let aside = |h: RigidBodyHandle| self.bystanders.contains(&h) || held(h);
        let alone = w
            .impulse_joints
            .iter()
            .all(|(_, j)| aside(j.body1()) || aside(j.body2()))
            && w.multibody_joints.iter().next().is_none()
            && w.bodies.iter().all(|(h, b)| {
                b.is_fixed()
                    || (b.is_kinematic() && b.colliders().is_empty())
                    || self.pegs.iter().any(|p| p.body == h)
                    || aside(h)
            });
        let now: Option<Vec<Vec3>> = self
            .pegs
            .iter()
            .enumerate()
            .map(|(i, p)| {
                // A held peg stands still in the window: its rate is none, and a coast
                // leaves it where its holder put it.
                if self.held.contains(&i) {
                    return Some(Vec3::ZERO);
                }
                w.bodies.get(p.body).and_then(|b| {
                    ((b.linvel() - belt).length() < STEADY_SPEED_MM_S
                        && b.angvel().length() < STEADY_TURN_RAD_S)
                        .then(|| b.translation())
                })
            })
            .collect();
        match now {
            Some(now) if alone => {
                self.steady.push_back(now);
                if self.steady.len() > STEADY_STEPS + 1 {
                    self.steady.pop_front();
                }
            }
            _ => self.steady.clear(),
        }
    }

    /// Each peg's displacement per step while the pegs have held steady for
    /// [`STEADY_STEPS`] steps, mm (the mean over them); `None` before.
    pub fn steady_step_mm(&self) -> Option<Vec<Vec3>> {
        if self.steady.len() <= STEADY_STEPS {
            return None;
        }
        let (first, last) = (self.steady.front()?, self.steady.back()?);
        let n = (self.steady.len() - 1) as f32;
        let mut rates = Vec::with_capacity(first.len());
        for (i, (a, b)) in first.iter().zip(last).enumerate() {
            let mean = (*b - *a) / n;
            // Every step of the window must have moved the peg by the mean.
            let even = self
                .steady
                .iter()
                .zip(self.steady.iter().skip(1))
                .all(|(p, q)| (q[i] - p[i] - mean).abs().max_element() < STEADY_SPREAD_MM);
            if !even {
                return None;
            }
            rates.push(mean);
        }
        Some(rates)
    }

    /// Stands in for `steps` steps of a world whose pegs ride the belt (or rest on it)
    /// steadily, as [`World::steady_step_mm`] finds: each peg moves on by its steady
    /// displacement per step, its turn and velocities kept; the simulated time goes on
    /// as the steps would have taken it. Steps instead while the pegs are not steady.
    ///
    /// A steady peg's pose after a coast is within a few micrometres of the simulated one
    /// (`tests/physics/settling.rs` measures it); the rest of the world does not move.
    pub fn coast(&mut self, steps: usize) {
        let Some(rates) = self.steady_step_mm() else {
            for _ in 0..steps {
                self.step();
            }
            return;
        };
        for (i, (peg, rate)) in self.pegs.iter().zip(&rates).enumerate() {
            if self.held.contains(&i) {
                continue;
            }
            if let Some(b) = self.world.bodies.get_mut(peg.body) {
                let at = b.translation() + *rate * steps as f32;
                b.set_translation(at, false);
            }
        }
        let dt = f64::from(self.world.integration_parameters.dt);
        for _ in 0..steps {
            self.time_s += dt;
        }
        // The window goes on from the pegs' new places, as the steps would have left it.
        let now: Vec<Vec3> = self
            .pegs
            .iter()
            .enumerate()
            .filter_map(|(i, p)| {
                let at = self.world.bodies.get(p.body).map(|b| b.translation());
                if self.held.contains(&i) {
                    at.map(|_| Vec3::ZERO)
                } else {
                    at
                }
            })
            .collect();
        self.steady.clear();
        let n = rates.len().min(now.len());
        for k in (0..=STEADY_STEPS).rev() {
            self.steady
                .push_back((0..n).map(|i| now[i] - rates[i] * k as f32).collect());
        }
    }

    /// Advances `steps` steps, coasting ([`World::coast`]) once the pegs hold steady.
    pub fn advance(&mut self, steps: usize) {
        let mut left = steps;
        while left > 0 {
            if self.steady_step_mm().is_some() {
                self.coast(left);
                return;
            }
            self.step();
            left -= 1;
        }
    }

    /// Whether the pegs hold steady, so that [`World::coast`] stands in for stepping.
    pub fn is_steady(&self) -> bool {
        self.steady_step_mm().is_some()
    }

    /// The simulated time since the world was built, s.
    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    /// Sets the belt surface speed along +x, mm/s (0 stops the belt).
    pub fn set_belt_speed_mm_s(&mut self, speed_mm_s: f64) {
        if self.hooks.speed_mm_s != speed_mm_s as f32 {
            self.steady.clear();
        }
        self.hooks.speed_mm_s = speed_mm_s as f32;
    }

    /// The belt surface speed along +x, mm/s.
    pub fn belt_speed_mm_s(&self) -> f64 {
        f64::from(self.hooks.speed_mm_s)
    }

    /// The number of pegs.
    pub fn peg_count(&self) -> usize {
        self.pegs.len()
    }

    /// Peg `i`'s pose (origin at its cross-section centroid, half-way up its axis).
    pub fn peg_pose(&self, i: usize) -> Option<(Vec3, Quat)> {
        let b = self.world.bodies.get(self.pegs.get(i)?.body)?;
        Some((b.translation(), *b.rotation()))
    }

    /// Moves peg `i` to a pose (origin at its centroid, mid-height), at rest.
    pub fn place_peg(&mut self, i: usize, position_mm: Vec3, rotation: Quat) -> Result<()> {
        let handle = self.pegs.get(i).ok_or(PhysicsError::NoSuchPeg(i))?.body;
        let body = self
            .world
            .bodies
            .get_mut(handle)
            .ok_or(PhysicsError::NoSuchPeg(i))?;
        body.set_position(Pose::from_parts(position_mm, rotation), true);
        body.set_linvel(Vec3::ZERO, true);
        body.set_angvel(Vec3::ZERO, true);
        self.steady.clear();
        Ok(())
    }

    /// Peg `i`'s rigid body, for a gripper to hold it.
    pub fn peg_body(&self, i: usize) -> Option<RigidBodyHandle> {
        self.pegs.get(i).map(|p| p.body)
    }

    /// Moves the kinematic body `body` (the robot's gripper) to `pose` by the end of the
    /// next step.
    pub fn set_next_kinematic_pose(&mut self, body: RigidBodyHandle, pose: Pose) {
        if let Some(b) = self.world.bodies.get_mut(body) {
            b.set_next_kinematic_position(pose);
        }
    }

    /// Puts the kinematic body `body` at `pose` at once, at rest: where a coast
    /// ([`World::coast`]) leaves a gripper that moves through free space.
    pub fn place_kinematic(&mut self, body: RigidBodyHandle, pose: Pose) {
        if let Some(b) = self.world.bodies.get_mut(body) {
            b.set_position(pose, false);
        }
    }

    /// Declares `bodies` (the robot's, added through [`World::rapier_mut`]) to touch no peg
    /// while they stay: the pegs' steadiness, and so [`World::coast`], leaves them and
    /// their joints out. Whoever declares them checks that they touch nothing before a
    /// coast, and declares none once they may touch.
    pub fn set_bystanders(&mut self, bodies: Vec<RigidBodyHandle>) {
        self.bystanders = bodies;
    }

    /// Declares pegs `pegs` (indices) held by the robot off the belt, moved only with its
    /// bodies: the pegs' steadiness leaves them and their joints out, and a coast leaves
    /// them where they are, for their holder to move ([`World::place_kinematic`] and
    /// [`World::rapier_for_bystanders`]). None are held after [`World::new`].
    pub fn set_held(&mut self, pegs: Vec<usize>) {
        self.held = pegs;
    }

    /// The rapier world itself, to move the declared bystanders ([`World::set_bystanders`])
    /// and held pegs ([`World::set_held`]) and nothing else: the pegs' steadiness stands,
    /// since what touches no peg on the belt cannot change their motion.
    pub fn rapier_for_bystanders(&mut self) -> &mut PhysicsWorld {
        &mut self.world
    }

    /// The rapier world itself, to read.
    pub fn rapier(&self) -> &PhysicsWorld {
        &self.world
    }

    /// The rapier world itself, for the robot's bodies and joints to join the cell.
    pub fn rapier_mut(&mut self) -> &mut PhysicsWorld {
        // What is done through it is not the steady motion the window measured.
        self.steady.clear();
        &mut self.world
    }

    /// The class of peg `i`.
    pub fn peg_shape(&self, i: usize) -> Option<Shape> {
        self.pegs.get(i).map(|p| p.shape)
    }

    /// Peg `i`'s linear velocity, mm/s.
    pub fn peg_velocity_mm_s(&self, i: usize) -> Option<Vec3> {
        Some(self.world.bodies.get(self.pegs.get(i)?.body)?.linvel())
    }

    /// Whether every peg moves with the belt surface (within 1 mm/s and 0.02 rad/s).
    pub fn is_at_rest(&self) -> bool {
        let belt = Vec3::new(self.hooks.speed_mm_s, 0.0, 0.0);
        self.pegs.iter().all(|p| {
            self.world
                .bodies
                .get(p.body)
                .is_some_and(|b| (b.linvel() - belt).length() < 1.0 && b.angvel().length() < 0.02)
        })
    }

    /// Steps with the belt stopped until the pegs are at rest (for 20 consecutive steps)
    /// or `max_time_s` has passed; returns the simulated time it took, s.
    pub fn settle(&mut self, max_time_s: f64) -> Result<f64> {
        let speed = self.hooks.speed_mm_s;
        self.set_belt_speed_mm_s(0.0);
        let start = self.time_s;
        let mut calm = 0;
        while calm < 20 {
            if self.time_s - start > max_time_s {
                self.set_belt_speed_mm_s(f64::from(speed));
                return Err(PhysicsError::Unsettled { max_time_s });
            }
            self.step();
            calm = if self.is_at_rest() { calm + 1 } else { 0 };
        }
        self.set_belt_speed_mm_s(f64::from(speed));
        Ok(self.time_s - start)
    }

    /// The deepest penetration among the current contacts, mm (0 when none overlap).
    pub fn max_penetration_mm(&self) -> f64 {
        let mut deepest = 0.0f32;
        for pair in self.world.narrow_phase.contact_pairs() {
            for m in pair.manifolds() {
                for p in &m.points {
                    deepest = deepest.max(-p.dist);
                }
            }
        }
        f64::from(deepest)
    }

    /// Height of the belt surface above the table, mm.
    pub fn belt_surface_z_mm(&self) -> f64 {
        f64::from(self.belt_surface_z_mm)
    }

    /// The poses of the pegs and the blocks, for the renderer.
    pub fn snapshot(&self) -> Snapshot {
        let mut bodies = Vec::with_capacity(self.pegs.len() + self.blocks.len());
        for p in &self.pegs {
            if let Some(b) = self.world.bodies.get(p.body) {
                bodies.push(BodyPose {
                    kind: BodyKind::Peg {
                        shape: p.shape,
                        length_mm: p.length_mm,
                    },
                    position_mm: b.translation(),
                    rotation: *b.rotation(),
                    velocity_mm_s: b.linvel(),
                });
            }
        }
        bodies.extend(self.blocks.iter().copied());
        Snapshot {
            time_s: self.time_s,
            belt_speed_mm_s: self.belt_speed_mm_s(),
            bodies,
        }
    }
}
