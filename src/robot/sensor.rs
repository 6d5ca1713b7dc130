//! The wrist's 6-axis force/torque sensor, read from the physics contacts.
//!
//! A real wrist sensor measures the wrench the held part exerts on the gripper: the
//! contact forces on the part, plus its weight, less its inertia (`m a`). We take the
//! contact forces from the solver (only the active solver contacts of each pair's
//! `solver_manifolds()`: the other points hold stale impulses), the normal impulse being
//! the step's total and the friction impulse the last substep's, hence the factor of the
//! substep count (`docs/engine-facts.md`). Noise: Gaussian, drawn from a ChaCha8
//! stream of the request's seed, at the resolution of an ATI Gamma-class sensor.

use glam::Vec3;
use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use rapier3d::prelude::*;

/// Standard deviation of the force noise, N.
pub const FORCE_NOISE_N: f64 = 0.02;
/// Standard deviation of the torque noise, N mm.
pub const TORQUE_NOISE_NMM: f64 = 0.5;

/// A force and a torque, N and N mm, in the world frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Wrench {
    /// Force, N.
    pub force_n: [f64; 3],
    /// Torque about the reference point, N mm.
    pub torque_nmm: [f64; 3],
}

impl Wrench {
    /// The component-wise difference `self - o`.
    pub fn minus(&self, o: &Wrench) -> Wrench {
        let mut w = *self;
        for i in 0..3 {
            w.force_n[i] -= o.force_n[i];
            w.torque_nmm[i] -= o.torque_nmm[i];
        }
        w
    }
}

/// The resultant of the contact forces on `body` (mN, mN mm about `about`), world frame.
pub fn contact_wrench_mn(world: &PhysicsWorld, body: RigidBodyHandle, about: Vec3) -> (Vec3, Vec3) {
    let dt = world.integration_parameters.dt;
    let substeps = world.integration_parameters.num_solver_iterations as f32;
    let (mut f, mut t) = (Vec3::ZERO, Vec3::ZERO);
    for pair in world.narrow_phase.contact_pairs() {
        for m in pair.solver_manifolds() {
            let sign = if m.data.rigid_body1 == Some(body) {
                1.0
            } else if m.data.rigid_body2 == Some(body) {
                -1.0
            } else {
                continue;
            };
            for c in m.data.solver_contacts.iter() {
                let id = (c.contact_id[0] & 0x7fff_ffff) as usize;
                let Some(pt) = m.points.get(id) else { continue };
                // Impulses as applied to the first body: the normal one along -normal.
                let imp =
                    -m.data.normal * pt.data.impulse + pt.data.warmstart_tangent_world * substeps;
                let force = sign * imp / dt;
                let (p1, p2) = m.data.solver_contact_world_points(c, &world.bodies);
                let at = (p1 + p2) * 0.5;
                f += force;
                t += (at - about).cross(force);
            }
        }
    }
    (f, t)
}

/// The sensor: a noise stream and the last velocity of the part, for its inertia.
pub struct ForceSensor {
    rng: ChaCha8Rng,
    noise_scale: f64,
}

impl ForceSensor {
    /// A sensor whose noise comes from `rng` (scale 0 turns the noise off).
    pub fn new(rng: ChaCha8Rng, noise_scale: f64) -> ForceSensor {
        ForceSensor { rng, noise_scale }
    }

    fn gauss(&mut self) -> f64 {
        // Box-Muller on two uniforms in (0, 1].
        let u1 = 1.0 - self.rng.random::<f64>();
        let u2 = self.rng.random::<f64>();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }

    /// The wrench the part exerts on the wrist, about the sensor origin `sensor_mm`
    /// (world frame, N and N mm): contacts plus weight less inertia, plus noise.
    /// `accel_mm_s2` is the part's centre-of-mass acceleration over the last step.
    pub fn read(
        &mut self,
        world: &PhysicsWorld,
        part: RigidBodyHandle,
        sensor_mm: Vec3,
        accel_mm_s2: Vec3,
    ) -> Wrench {
        let (fc, tc) = contact_wrench_mn(world, part, sensor_mm);
        let (mass, com) = world
            .bodies
            .get(part)
            .map(|b| (b.mass(), b.center_of_mass()))
            .unwrap_or((0.0, sensor_mm));
        let inertial = (world.gravity - accel_mm_s2) * mass;
        let f = fc + inertial;
        let t = tc + (com - sensor_mm).cross(inertial);
        let mut w = Wrench::default();
        for i in 0..3 {
            w.force_n[i] = f64::from(f[i]) * 1e-3 + self.noise_scale * FORCE_NOISE_N * self.gauss();
            w.torque_nmm[i] =
                f64::from(t[i]) * 1e-3 + self.noise_scale * TORQUE_NOISE_NMM * self.gauss();
        }
        w
    }
}
