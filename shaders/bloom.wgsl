// Bloom: light over the sensor's full scale spreads into a halo round its source (the
// charge a CCD pixel cannot hold spills into its neighbours, and the lens's glare). The
// light over full scale is the radiance times exposure, gain and vignetting, less 1; the
// sensor pass adds sensor.bloom_strength of it back, spread by a Gaussian of
// sensor.bloom_radius_px. The halo is spread from the radiance before the lens blur: the
// lens's 0.7 px is small against the halo's few px.
//
// A halo is smooth, so it is spread at a quarter of the resolution, in two passes on
// 4 x 4 blocks: `fs_down` averages the over-range light of each block (four gathers of
// 2 x 2 pixels), `fs_blur` blurs it with a Gaussian of sigma_q quarter-resolution px,
// and the sensor pass reads it back bilinearly. The block average (variance
// (4^2 - 1) / 12 px^2) and the bilinear read (a tent of +/- 4 px, 4^2 / 6 px^2) spread it
// too, so sigma_q is chosen so that the three together have the variance
// bloom_radius_px^2 (hence its least value, 2 px). At full resolution a halo of 3 px
// needs some 40 taps a pixel; here it costs about one. The renderer writes the blur's
// taps as constants in place of the line `// BLOOM TAPS` (one `sum += w_i w_j * tap(d)`
// per offset d of the kernel's square, the kernel that of the lens, `kernels::gaussian_kernel`).
// The vertex stage `vs_main` is shaders/full_screen.wgsl, which the renderer prepends.

struct Bloom {
    // x: exposure * gain; y: vignetting; z: distance from the principal point to the
    // farthest corner (px); w: unused.
    p: vec4<f32>,
    // x, y: the principal point (px).
    q: vec4<f32>,
};

@group(0) @binding(0) var source: texture_2d<f32>;
@group(0) @binding(1) var<uniform> bloom: Bloom;
// Nearest, clamped to the edge (for the gathers).
@group(0) @binding(3) var nearest: sampler;

// The over-range light of the 2 x 2 pixels whose shared corner is `corner` (px). The
// vignetting at the corner serves all four (it changes by under 0.1% a pixel).
fn over4(corner: vec2<f32>, size: vec2<f32>) -> f32 {
    let e = textureGather(0, source, nearest, corner / size);
    let r = distance(corner, bloom.q.xy) / bloom.p.z;
    let scale = bloom.p.x * (1.0 - bloom.p.y * r * r);
    let over = max(e * scale - vec4<f32>(1.0), vec4<f32>(0.0));
    return over.x + over.y + over.z + over.w;
}

@fragment
fn fs_down(@builtin(position) frag: vec4<f32>) -> @location(0) vec4<f32> {
    let size = vec2<f32>(textureDimensions(source));
    let origin = floor(frag.xy) * 4.0;
    let sum = over4(origin + vec2<f32>(1.0, 1.0), size) + over4(origin + vec2<f32>(3.0, 1.0), size)
        + over4(origin + vec2<f32>(1.0, 3.0), size) + over4(origin + vec2<f32>(3.0, 3.0), size);
    return vec4<f32>(sum / 16.0, 0.0, 0.0, 1.0);
}

fn tap(p: vec2<i32>, d: vec2<i32>) -> f32 {
    let last = vec2<i32>(textureDimensions(source)) - vec2<i32>(1, 1);
    return textureLoad(source, clamp(p + d, vec2<i32>(0, 0), last), 0).x;
}

@fragment
fn fs_blur(@builtin(position) frag: vec4<f32>) -> @location(0) vec4<f32> {
    let p = vec2<i32>(frag.xy);
    var sum = 0.0;
    // BLOOM TAPS
    return vec4<f32>(sum, 0.0, 0.0, 1.0);
}
