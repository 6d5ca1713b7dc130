//! Headless rendering of camera frames (wgpu, no window or surface) and their ground truth.
//!
//! A frame is: a shadow-map depth pass from the key light, a lit pass (diffuse + specular,
//! emissive LEDs; a calibration target's print as each pixel's exact share) into a linear
//! radiance target; when something moves during the exposure, a motion pass smearing the
//! belt and what rides it along image x (`shaders/motion.wgsl`); when the lens distorts,
//! the distortion pass (`shaders/distort.wgsl`, with some or all of the lens's blur); the
//! bloom of the light over full scale, spread at a quarter of the resolution
//! (`shaders/bloom.wgsl`); then the sensor's compute pass (`shaders/sensor.wgsl`, a tile of
//! 4 x 4 pixels an invocation): the lens's point spread (what the distortion pass left of
//! it), then the camera sensor model (exposure, gain, vignetting, the halo, gamma, noise,
//! saturation, 8-bit quantisation), then a readback to an 8-bit greyscale image. Random terms (light variation, noise) all derive
//! from the frame's seed; the velocities that smear come from the snapshot.

#![warn(missing_docs)]

pub mod camera;
pub mod error;
mod gpu;
pub mod mesh;
pub mod truth;

pub use camera::CameraModel;
pub use error::RenderError;
pub use gpu::{FrameWindow, LAVAPIPE_THREADS_VAR, NO_ADAPTER_HINT, Renderer, lavapipe_threads};
pub use truth::{CameraIntrinsics, GroundTruth, PartKind, PartTruth};

// Settling bodies before they are drawn is the cell's job (`cell::camera`): this module
// draws snapshots and never reaches into the physics.

use crate::scene::Scene;
use crate::scene::snapshot::{BodyKind, BodyPose, Snapshot};
use glam::{Quat, Vec3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The lights of one frame, drawn from the scene's ranges.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lighting {
    /// Unit direction towards the key light (world frame).
    pub key_direction: Vec3,
    /// Key light irradiance.
    pub key_intensity: f32,
    /// Ambient irradiance.
    pub ambient_intensity: f32,
}

impl Lighting {
    /// The nominal lights of the scene, scaled by `light_gain`.
    pub fn nominal(scene: &Scene, light_gain: f64) -> Lighting {
        let k = &scene.lights.key;
        Lighting {
            key_direction: direction(k.azimuth_deg.0, k.elevation_deg.0),
            key_intensity: (k.intensity.0 * light_gain) as f32,
            ambient_intensity: (scene.lights.ambient.intensity.0 * light_gain) as f32,
        }
    }

    /// Lights drawn within the scene's randomisation ranges from `seed`, scaled by
    /// `light_gain` (the experiment's illumination level).
    pub fn draw(scene: &Scene, seed: u64, light_gain: f64) -> Lighting {
        // A stream apart from the physics placement's, so that both stay independent.
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x6c69_6768_7473_0001);
        let k = &scene.lights.key;
        let a = &scene.lights.ambient;
        let uniform = |rng: &mut ChaCha8Rng, lo: f64, hi: f64| {
            if hi > lo {
                rng.random_range(lo..hi)
            } else {
                lo
            }
        };
        let j = k.direction_jitter_deg.0;
        let az = k.azimuth_deg.0 + uniform(&mut rng, -j, j);
        let el = (k.elevation_deg.0 + uniform(&mut rng, -j, j)).clamp(5.0, 90.0);
        let key = uniform(&mut rng, k.intensity_range[0].0, k.intensity_range[1].0);
        let amb = uniform(&mut rng, a.intensity_range[0].0, a.intensity_range[1].0);
        Lighting {
            key_direction: direction(az, el),
            key_intensity: (key * light_gain) as f32,
            ambient_intensity: (amb * light_gain) as f32,
        }
    }
}

fn direction(azimuth_deg: f64, elevation_deg: f64) -> Vec3 {
    let (az, el) = (azimuth_deg.to_radians(), elevation_deg.to_radians());
    Vec3::new(
        (el.cos() * az.cos()) as f32,
        (el.cos() * az.sin()) as f32,
        el.sin() as f32,
    )
    .normalize()
}

/// The blocks of the scene at their placed poses (no physics needed: they are fixed).
pub fn placed_blocks(scene: &Scene) -> Snapshot {
    let bodies = scene
        .blocks
        .iter()
        .map(|b| BodyPose {
            kind: BodyKind::Block {
                hole: scene.hole_shape(b),
                chamfer: b.chamfer,
            },
            position_mm: Vec3::new(b.centre_xy_mm[0].0 as f32, b.centre_xy_mm[1].0 as f32, 0.0),
            rotation: Quat::from_rotation_z(b.yaw_deg.0.to_radians() as f32),
            velocity_mm_s: Vec3::ZERO,
        })
        .collect();
    Snapshot {
        time_s: 0.0,
        belt_speed_mm_s: 0.0,
        bodies,
    }
}
