// Camera sensor model, on the radiance the lens blurred (`lens_blur`, shaders/lens.wgsl,
// compiled with this file): exposure and gain, vignetting, the bloom halo (spread by
// shaders/bloom.wgsl), gamma, Gaussian read noise and signal-dependent shot noise,
// saturation and 8-bit quantisation. Every random term comes from a hash of (pixel,
// seed), so a frame is a pure function of the scene and the seed.
// The vertex stage `vs_main` is shaders/full_screen.wgsl, which the renderer prepends.

struct Sensor {
    // x: exposure * gain, y: gamma, z: vignetting, w: read noise (grey levels).
    a: vec4<f32>,
    // x: shot noise at full scale (grey levels), y, z: principal point (px),
    // w: distance from the principal point to the farthest corner (px).
    b: vec4<f32>,
    // x: the hash of the seed (its low and high words), computed once per frame.
    seed: vec4<u32>,
    // x: the bloom strength (the share of the light over full scale in the halo).
    c: vec4<f32>,
};

// The radiance (x), after the motion pass when something moves.
@group(0) @binding(0) var radiance: texture_2d<f32>;
@group(0) @binding(1) var<uniform> sensor: Sensor;
// The spread over-range light at a quarter of the resolution, read bilinearly.
@group(0) @binding(2) var halo: texture_2d<f32>;
// Bilinear, clamped to the edge: for the halo, and the lens's taps where it can.
@group(0) @binding(3) var linear_sampler: sampler;

fn pcg(v: u32) -> u32 {
    let state = v * 747796405u + 2891336453u;
    let word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return (word >> 22u) ^ word;
}

// A uniform number in (0, 1].
fn unit(h: u32) -> f32 {
    return (f32(h >> 8u) + 1.0) / 16777216.0;
}

@fragment
fn fs_main(@builtin(position) frag: vec4<f32>) -> @location(0) vec4<f32> {
    let px = vec2<u32>(frag.xy);
    let e = lens_blur(vec2<i32>(px));
    let uv = frag.xy / (4.0 * vec2<f32>(textureDimensions(halo)));
    let spread = textureSampleLevel(halo, linear_sampler, uv, 0.0).x;
    let r = distance(frag.xy, sensor.b.yz) / sensor.b.w;
    let signal = max(e * sensor.a.x * (1.0 - sensor.a.z * r * r) + sensor.c.x * spread, 0.0);
    let tone = pow(min(signal, 4.0), sensor.a.y);
    // Box-Muller from two hashed uniforms.
    let h1 = pcg(px.x ^ pcg(px.y ^ sensor.seed.x));
    let h2 = pcg(h1 ^ 0x9e3779b9u);
    let g = sqrt(-2.0 * log(unit(h1))) * cos(6.2831853 * unit(h2));
    let sigma = sqrt(sensor.a.w * sensor.a.w + sensor.b.x * sensor.b.x * min(tone, 1.0));
    let grey = clamp(tone * 255.0 + sigma * g, 0.0, 255.0);
    let q = round(grey) / 255.0;
    return vec4<f32>(q, q, q, 1.0);
}
