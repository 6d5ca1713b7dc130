// Motion pass: the belt and what rides on it move during the exposure, so each of their
// pixels integrates the radiance over the stretch of image x the surface crossed. The
// lit pass gives, per pixel, the radiance and the smear's length along image x (px);
// the exposure is centred on the snapshot's instant, so a pixel sees the moving layer
// over [x - L/2, x + L/2] (a box of length L, its partly covered end pixels weighed by
// their overlap). Only moving pixels are smeared, and only with moving samples: the
// moving layer (belt, pegs, their shadows) is averaged apart from the static one
// (rails, table, LEDs). What that leaves out is the moving layer passing over a static
// surface, which in this cell only a peg's top overhanging a rail in perspective does.
// The vertex stage `vs_main` is shaders/full_screen.wgsl, which the renderer prepends.

@group(0) @binding(0) var radiance: texture_2d<f32>;
@group(0) @binding(2) var smear: texture_2d<f32>;

// The radiance (x) and the smear (y) of pixel p.
fn at(p: vec2<i32>) -> vec2<f32> {
    return vec2<f32>(textureLoad(radiance, p, 0).x, textureLoad(smear, p, 0).x);
}

// Beyond this many pixels the box is integrated by as many evenly spaced samples.
const MAX_TAPS: i32 = 256;

@fragment
fn fs_main(@builtin(position) frag: vec4<f32>) -> @location(0) vec4<f32> {
    let p = vec2<i32>(frag.xy);
    let here = at(p);
    let len = abs(here.y);
    if len == 0.0 {
        return vec4<f32>(here.x, 0.0, 0.0, 1.0);
    }
    let last = i32(textureDimensions(radiance).x) - 1;
    // Offsets from this pixel (which covers [-0.5, 0.5)): the pixel k over covers
    // [k - 0.5, k + 0.5). Relative, so that a tiny box keeps its weight in f32.
    let b = 0.5 * len;
    let k1 = i32(floor(b + 0.5));
    var sum = 0.0;
    var weight = 0.0;
    if 2 * k1 < MAX_TAPS {
        for (var k = -k1; k <= k1; k++) {
            let s = at(vec2<i32>(clamp(p.x + k, 0, last), p.y));
            let w = min(b, f32(k) + 0.5) - max(-b, f32(k) - 0.5);
            if s.y != 0.0 {
                sum += w * s.x;
                weight += w;
            }
        }
    } else {
        let step = len / f32(MAX_TAPS);
        for (var k = 0; k < MAX_TAPS; k++) {
            let j = p.x + i32(floor(-b + (f32(k) + 0.5) * step + 0.5));
            let s = at(vec2<i32>(clamp(j, 0, last), p.y));
            if s.y != 0.0 {
                sum += s.x;
                weight += 1.0;
            }
        }
    }
    // The pixel itself is moving and inside its own box, so weight > 0.
    return vec4<f32>(sum / max(weight, 1e-6), 0.0, 0.0, 1.0);
}
