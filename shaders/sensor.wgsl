// Camera sensor model: the lens blur, exposure and gain, vignetting, the bloom halo
// (spread by shaders/bloom.wgsl), gamma, Gaussian read noise and signal-dependent shot
// noise, saturation and 8-bit quantisation. Every random term comes from a hash of
// (pixel, seed), so a frame is a pure function of the scene and the seed.
//
// A compute pass, one invocation a tile of 4 x 4 pixels. The lens's point spread (a
// Gaussian of the scene's sensor.lens_blur_px: aberrations, defocus, the pixel's own
// aperture) reads a pixel's neighbours, and neighbouring pixels read the same ones: a
// tile reads its (4 + 2R)^2 pixels once, and blurs them along x and then y, where a
// fragment pass read (2R + 1)^2 texels for each pixel (on lavapipe those reads were
// two thirds of the pass). The tile is also the bloom halo's block, so the halo's
// bilinear read back is nine texels a tile at fixed fractions. Four pixels of a row pack
// into one word of `grey`, the 8-bit frame that the readback copies.
//
// The lens kernel is the outer product of a 1D kernel w(-R..R) with itself, sampled on
// the pixel grid: for a blur up to 0.75 px the three taps (a, 1 - 2a, a), a = sigma^2 / 2;
// wider, a Gaussian sampled out to R = ceil(2 sigma - 0.5); either way with the variance
// sigma^2, so that an edge spreads by what the key says. The renderer writes the tile's
// reads and sums in place of the line `// TILE` (src/render/gpu/kernels.rs
// `sensor_tile_wgsl`): the weights as constants, every read and sum spelled out (a loop
// over a weight array costs lavapipe several times more). Pixels outside the frame take
// the value of the nearest edge pixel.

struct Sensor {
    // x: exposure * gain, y: gamma, z: vignetting, w: read noise (grey levels).
    a: vec4<f32>,
    // x: shot noise at full scale (grey levels), y, z: principal point (px),
    // w: distance from the principal point to the farthest corner (px).
    b: vec4<f32>,
    // x: the hash of the seed (its low and high words), computed once per frame; y: the
    // words in a row of `grey`; z: the windows drawn; w: the frame's height, px.
    seed: vec4<u32>,
    // x: the bloom strength (the share of the light over full scale in the halo).
    c: vec4<f32>,
};

// The radiance (x), after the motion or the distortion pass when there is one.
@group(0) @binding(0) var radiance: texture_2d<f32>;
@group(0) @binding(1) var<uniform> sensor: Sensor;
// The spread over-range light, one texel a 4 x 4 block.
@group(0) @binding(2) var halo: texture_2d<f32>;
// The windows drawn (x0, y0, x1, y1, px, half-open): the whole frame, or the servo's.
@group(0) @binding(3) var<storage, read> windows: array<vec4<u32>>;
// The frame, four pixels a word (the first in the low byte), rows padded to whole words.
@group(0) @binding(4) var<storage, read_write> grey: array<u32>;

fn rad(p: vec2<i32>) -> f32 {
    let last = vec2<i32>(textureDimensions(radiance)) - vec2<i32>(1, 1);
    return textureLoad(radiance, clamp(p, vec2<i32>(0, 0), last), 0).x;
}

fn halo_texel(q: vec2<i32>) -> f32 {
    let last = vec2<i32>(textureDimensions(halo)) - vec2<i32>(1, 1);
    return textureLoad(halo, clamp(q, vec2<i32>(0, 0), last), 0).x;
}

fn pcg(v: u32) -> u32 {
    let state = v * 747796405u + 2891336453u;
    let word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return (word >> 22u) ^ word;
}

// A uniform number in (0, 1].
fn unit(h: u32) -> f32 {
    return (f32(h >> 8u) + 1.0) / 16777216.0;
}

// Whether the frame is drawn in windows (the servo's), else whole: set per pipeline, so
// that a whole frame's pixels skip the windows' test (lavapipe runs both sides of a test
// that differs between pixels, and the test's loop cost a frame without the lens blur
// more than the fragment pass it replaced).
override WINDOWED: bool = true;

// Whether pixel `p` lies in one of the windows.
fn shown(p: vec2<i32>) -> bool {
    for (var i = 0u; i < sensor.seed.z; i++) {
        let w = vec4<i32>(windows[i]);
        if p.x >= w.x && p.y >= w.y && p.x < w.z && p.y < w.w {
            return true;
        }
    }
    return false;
}

// The grey level of pixel `p` for the blurred radiance `e` and the halo `spread`; 0
// outside the windows (`whole`: the tile lies inside its window).
fn respond(p: vec2<i32>, e: f32, spread: f32, whole: bool) -> u32 {
    let px = vec2<u32>(p);
    let r = distance(vec2<f32>(p) + 0.5, sensor.b.yz) / sensor.b.w;
    let signal = max(e * sensor.a.x * (1.0 - sensor.a.z * r * r) + sensor.c.x * spread, 0.0);
    let tone = pow(min(signal, 4.0), sensor.a.y);
    // Box-Muller from two hashed uniforms.
    let h1 = pcg(px.x ^ pcg(px.y ^ sensor.seed.x));
    let h2 = pcg(h1 ^ 0x9e3779b9u);
    let g = sqrt(-2.0 * log(unit(h1))) * cos(6.2831853 * unit(h2));
    let sigma = sqrt(sensor.a.w * sensor.a.w + sensor.b.x * sensor.b.x * min(tone, 1.0));
    let level = u32(round(clamp(tone * 255.0 + sigma * g, 0.0, 255.0)));
    if !WINDOWED {
        return level;
    }
    return select(0u, level, whole || shown(p));
}

// Stores row `r` of the tile at `o` (its four pixels' levels packed), if the frame has it.
fn store_row(o: vec2<i32>, r: i32, word: u32) {
    let y = o.y + r;
    if y < i32(sensor.seed.w) {
        grey[u32(y) * sensor.seed.y + u32(o.x) / 4u] = word;
    }
}

@compute @workgroup_size(8, 8, 1)
fn cs_main(@builtin(global_invocation_id) id: vec3<u32>) {
    let win = vec4<i32>(windows[id.z]);
    // Tiles on the halo's blocks: their corners on multiples of 4 px.
    let o = vec2<i32>((win.x & ~3) + 4 * i32(id.x), (win.y & ~3) + 4 * i32(id.y));
    if o.x >= win.z || o.y >= win.w {
        return;
    }
    let whole = o.x >= win.x && o.y >= win.y && o.x + 4 <= win.z && o.y + 4 <= win.w;
    let ho = o / 4;
    // TILE
}
