// The lens: its point spread (aberrations, defocus, the pixel's own aperture) as a
// Gaussian of the scene's sensor.lens_blur_px, on the linear radiance (after the motion
// pass), before the sensor responds. The sensor pass (shaders/sensor.wgsl, with which
// this file is compiled) calls `lens_blur` first: a pass of its own would write and read
// the whole frame once more, which on a CPU rasteriser costs as much as the taps.
//
// The kernel is the outer product of a 1D kernel w(-R..R) with itself, sampled on the
// pixel grid: for a blur up to 0.75 px the three taps (a, 1 - 2a, a), a = sigma^2 / 2;
// wider, a Gaussian sampled out to R = ceil(2 sigma - 0.5); either way with the variance
// sigma^2, so that an edge spreads by what the key says. The renderer writes the taps as
// constants in place of the line `// LENS TAPS` (a loop over a weight array costs
// lavapipe several times more): one `lens_tap` per offset, or, for the three-tap kernel
// on a filterable radiance, four bilinear reads at (+/-2a, +/-2a) px (each one weighs
// two pixels by (1 - 2a, 2a) along each axis, and their mean is the 3 x 3 kernel) in
// place of nine reads. Pixels outside the frame take the value of the nearest edge pixel.

fn lens_tap(p: vec2<i32>, last: vec2<i32>, di: i32, dj: i32) -> f32 {
    return textureLoad(radiance, clamp(p + vec2<i32>(di, dj), vec2<i32>(0, 0), last), 0).x;
}

// The radiance read bilinearly at `uv` (texture coordinates), where it is filterable.
fn lens_bilinear(uv: vec2<f32>) -> f32 {
    return textureSampleLevel(radiance, linear_sampler, uv, 0.0).x;
}

fn lens_blur(p: vec2<i32>) -> f32 {
    let size = textureDimensions(radiance);
    // For the per-offset reads, and the bilinear ones.
    let last = vec2<i32>(size) - vec2<i32>(1, 1);
    let inv = 1.0 / vec2<f32>(size);
    var sum = 0.0;
    // LENS TAPS
    return sum;
}
