//! The WGSL sources, each with the shared snippets it uses prepended (WGSL has no
//! include), and the generated kernels written into them.

use super::kernels::{Resampling, bloom_taps_wgsl, sensor_tile_wgsl};

/// `shaders/$snippet` followed by `shaders/$file`, as one source.
macro_rules! after_snippet {
    ($snippet:literal, $file:literal) => {
        concat!(
            include_str!(concat!("../../../shaders/", $snippet)),
            include_str!(concat!("../../../shaders/", $file))
        )
    };
}

/// The shadow pass, after the uniforms it shares with the lit pass.
pub(super) const SHADOW: &str = after_snippet!("common.wgsl", "shadow.wgsl");
/// The lit pass, after the uniforms it shares with the shadow pass.
pub(super) const LIT: &str = after_snippet!("common.wgsl", "lit.wgsl");
/// The motion pass, after the full-screen vertex stage.
pub(super) const MOTION: &str = after_snippet!("full_screen.wgsl", "motion.wgsl");
/// The distortion pass, after the full-screen vertex stage; `// DISTORTION` still to fill.
pub(super) const DISTORT: &str = after_snippet!("full_screen.wgsl", "distort.wgsl");
/// The bloom passes, after the full-screen vertex stage; `// BLOOM TAPS` still to fill.
pub(super) const BLOOM: &str = after_snippet!("full_screen.wgsl", "bloom.wgsl");
/// The sensor pass (a compute pass); `// TILE` still to fill.
pub(super) const SENSOR: &str = include_str!("../../../shaders/sensor.wgsl");

/// The bloom source for the down pass, which reads no taps.
pub(super) fn bloom_without_taps() -> String {
    BLOOM.replace("// BLOOM TAPS", "")
}

/// The bloom source whose blur holds the 1D kernel `halo` as constants.
pub(super) fn bloom_with_taps(halo: &[f64]) -> String {
    BLOOM.replace("    // BLOOM TAPS\n", &bloom_taps_wgsl(halo))
}

/// The sensor source whose tiles blur by the lens's 1D kernel `lens`, as constants.
pub(super) fn sensor_with_lens(lens: &[f64]) -> String {
    SENSOR.replace("    // TILE\n", &sensor_tile_wgsl(lens))
}

/// The distortion source holding the lens `[k1, k2, p1, p2, focal_px, cx_px, cy_px,
/// lens_blur_px]` as constants, resampling as [`Resampling::for_blur`] says for its blur,
/// its bilinear taps read as such where the radiance is `filterable` (texel by texel
/// where not).
pub(super) fn distort_with(lens: &[f64; 8], filterable: bool) -> String {
    let resampling = Resampling::for_blur(lens[7]);
    let reach = resampling.reach_px();
    let consts = format!(
        "const K = vec4<f32>({:?}, {:?}, {:?}, {:?});\nconst FOCAL = {:?};\n\
         const CENTRE = vec2<f32>({:?}, {:?});\nconst SIGMA = {:?};\nconst REACH = {reach};\n\
         const BSPLINE = {};\nconst PAIRS = {filterable};\n",
        lens[0] as f32,
        lens[1] as f32,
        lens[2] as f32,
        lens[3] as f32,
        lens[4] as f32,
        lens[5] as f32,
        lens[6] as f32,
        resampling.gaussian_sigma_px() as f32,
        resampling == Resampling::BSpline,
    );
    DISTORT.replace("// DISTORTION\n", &consts)
}

/// A shader module compiled from WGSL `src`.
pub(super) fn module(device: &wgpu::Device, label: &str, src: &str) -> wgpu::ShaderModule {
    device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(label),
        source: wgpu::ShaderSource::Wgsl(src.into()),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use wgpu::naga;

    /// Every form of the distortion pass that a lens can ask for is valid WGSL: the
    /// cubic (no blur, or one under 0.5 px), the Gaussian (0.5 px) and the B-spline (0.7
    /// and 1.25 px), each read in bilinear taps (an adapter whose 32-bit floats filter,
    /// as lavapipe's do) and texel by texel (one whose do not). A machine runs only the
    /// forms its adapter asks for; naga checks them all.
    #[test]
    fn every_form_of_the_distortion_pass_is_valid_wgsl() {
        let lens = |sigma: f64| [-0.08, 0.05, 3e-4, -2e-4, 1600.0, 320.0, 240.0, sigma];
        for sigma in [0.0, 0.5, 0.7, 1.25] {
            for filterable in [false, true] {
                let src = distort_with(&lens(sigma), filterable);
                let module = naga::front::wgsl::parse_str(&src)
                    .unwrap_or_else(|e| panic!("blur {sigma}, filterable {filterable}: {e}"));
                naga::valid::Validator::new(
                    naga::valid::ValidationFlags::all(),
                    naga::valid::Capabilities::empty(),
                )
                .validate(&module)
                .unwrap_or_else(|e| panic!("blur {sigma}, filterable {filterable}: {e:?}"));
            }
        }
    }
}
