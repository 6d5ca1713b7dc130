//! Where the vision service's frames come from when it looks at the simulated cell.

use super::FrameSource;
use crate::scene::Scene;
use image::GrayImage;

/// The rendered camera of a stand-alone cell (`twin serve` without `--frames`): every
/// request for zone 1 brings a fresh set of pegs to rest on the belt (seed, seed + 1, ...)
/// and renders it; zone 2 shows the fixed female blocks.
pub struct RenderedCamera {
    scene: Scene,
    seed: u64,
    frames: u64,
}

impl RenderedCamera {
    /// A camera over `scene` whose frames draw their randomness from `seed` onwards.
    pub fn standalone(scene: Scene, seed: u64) -> anyhow::Result<RenderedCamera> {
        scene.zone(1)?;
        scene.zone(2)?;
        Ok(RenderedCamera {
            scene,
            seed,
            frames: 0,
        })
    }
}

impl FrameSource for RenderedCamera {
    fn acquire(&mut self, zone: u8) -> anyhow::Result<GrayImage> {
        let seed = self.seed.wrapping_add(self.frames);
        self.frames += 1;
        let (frame, _) = crate::render::render_zone(&self.scene, zone as usize, seed, 1.0)?;
        Ok(frame)
    }
}
