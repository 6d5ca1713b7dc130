// Lens distortion: the lit (or smeared) radiance is what a distortion-free pinhole sees;
// the lens moves each point of it by Brown-Conrady's model (OpenCV's k1, k2, p1, p2 on
// normalised coordinates, src/render/camera.rs `distort`). Each output pixel takes the
// radiance where its centre came from: its normalised point undistorted by OpenCV's
// fixed-point iteration (`undistort` there). A bilinear read there would be a two-tap
// filter whose spread and skew change with the fraction of a pixel it reads at; the
// lens's shift is coherent over the frame, so that skew moves the edges and corners of a
// whole ring of the frame alike (by up to 0.03 px on a checker's corner, which biased a
// calibration's k1 and k2). So the pass reads with a filter whose moments do not depend
// on the fraction (src/render/gpu/kernels.rs `Resampling`):
// - BSPLINE (lens blurs of 0.577 px and more, the cameras this twin models): the cubic
//   B-spline's 4 x 4 weights, whose mean offset (0), variance (1/3 px^2) and third
//   moment (0) are the same at every fraction. Its spread is part of the lens's blur
//   (four 1 px boxes, a pixel's own aperture among them), and the sensor pass blurs by
//   the variance left.
// - SIGMA > 0 (blurs of 0.5 px up to the B-spline's): the lens's Gaussian of SIGMA
//   centred at the exact point, the pixels within REACH of it (its moments do not depend
//   on the fraction to exp(-2 pi^2 SIGMA^2), 7e-3 at 0.5 px); the sensor blurs no further.
// - Otherwise (sharper lenses): cubic Lagrange interpolation over the 4 x 4 nearest
//   pixels, which reproduces cubics (no spread, but a response that changes with the
//   fraction), and the sensor pass blurs.
// Beyond the frame's edge (a barrel lens's corners look a few pixels past it) the edge
// pixel is repeated.
// The renderer writes the lens's constants in place of the line `// DISTORTION`:
// K (k1, k2, p1, p2), FOCAL (px), CENTRE (the principal point, px), SIGMA (the Gaussian
// this pass applies, px, or 0), REACH (its taps either side, at most 8), BSPLINE and
// PAIRS (whether the radiance filters, so that one bilinear read weighs two taps a side).
// The vertex stage `vs_main` is shaders/full_screen.wgsl, which the renderer prepends.

@group(0) @binding(0) var radiance: texture_2d<f32>;
// Bilinear, clamped to the edge (the sensor pass's): where PAIRS, each read weighs two
// neighbouring taps along each axis, four reads for the B-spline's 4 x 4 taps and nine
// for the Gaussian's 6 x 6 (a texel read at a point that depends on the pixel costs
// lavapipe about 3 ms of CPU a frame). Its fraction is kept to 1/256 (lavapipe's
// sub-texel precision), a tap pair's centre to 0.002 px.
@group(0) @binding(3) var linear_sampler: sampler;
// Where each pixel's radiance came from (texel coordinates), which `fs_map` draws once
// per lens and frame size: the undistortion's iteration costs lavapipe more than a
// texel read, and depends on the lens alone.
@group(0) @binding(2) var came_from: texture_2d<f32>;

// DISTORTION

fn texel(p: vec2<i32>, last: vec2<i32>) -> f32 {
    return textureLoad(radiance, clamp(p, vec2<i32>(0, 0), last), 0).x;
}

// The radiance read bilinearly at `uv`.
fn filtered(uv: vec2<f32>) -> f32 {
    return textureSampleLevel(radiance, linear_sampler, uv, 0.0).x;
}

// Where the radiance of the pixel whose centre is `frag` came from, in texel
// coordinates (texel centres at whole numbers).
fn source_of(frag: vec2<f32>) -> vec2<f32> {
    let d = (frag - CENTRE) / FOCAL;
    var u = d;
    for (var i = 0; i < 10; i++) {
        let r2 = dot(u, u);
        let radial = 1.0 + K.x * r2 + K.y * r2 * r2;
        let t = vec2<f32>(
            2.0 * K.z * u.x * u.y + K.w * (r2 + 2.0 * u.x * u.x),
            K.z * (r2 + 2.0 * u.y * u.y) + 2.0 * K.w * u.x * u.y,
        );
        u = (d - t) / radial;
    }
    // Texel centres lie at half pixels.
    return CENTRE + FOCAL * u - vec2<f32>(0.5, 0.5);
}

@fragment
fn fs_map(@builtin(position) frag: vec4<f32>) -> @location(0) vec4<f32> {
    return vec4<f32>(source_of(frag.xy), 0.0, 1.0);
}

@fragment
fn fs_main(@builtin(position) frag: vec4<f32>) -> @location(0) vec4<f32> {
    let src = textureLoad(came_from, vec2<i32>(frag.xy), 0).xy;
    let base = floor(src);
    let p = vec2<i32>(base);
    let last = vec2<i32>(textureDimensions(radiance)) - vec2<i32>(1, 1);
    var sum = 0.0;
    if BSPLINE {
        let t = src - base;
        let w = bspline(t.x);
        let v = bspline(t.y);
        if PAIRS {
            // Taps -1 and 0 in one read, 1 and 2 in the other, each axis; the texel
            // centres lie at half pixels.
            let size = vec2<f32>(textureDimensions(radiance));
            let g = vec4<f32>(w.x + w.y, w.z + w.w, v.x + v.y, v.z + v.w);
            let lo = (base + vec2<f32>(w.y / g.x, v.y / g.z) - 0.5) / size;
            let hi = (base + vec2<f32>(w.w / g.y, v.w / g.w) + 1.5) / size;
            sum = g.z * (g.x * filtered(lo) + g.y * filtered(vec2<f32>(hi.x, lo.y)))
                + g.w * (g.x * filtered(vec2<f32>(lo.x, hi.y)) + g.y * filtered(hi));
        } else {
            for (var j = 0; j < 4; j++) {
                var row = 0.0;
                for (var i = 0; i < 4; i++) {
                    row += w[i] * texel(p + vec2<i32>(i - 1, j - 1), last);
                }
                sum += v[j] * row;
            }
        }
    } else if SIGMA > 0.0 {
        let t = src - base;
        // The 2 REACH pixels from floor(src) - REACH + 1 on, each axis.
        var wx: array<f32, 16>;
        var wy: array<f32, 16>;
        var sx = 0.0;
        var sy = 0.0;
        for (var i = 0; i < 2 * REACH; i++) {
            let o = f32(i - REACH + 1);
            let ex = (o - t.x) / SIGMA;
            let ey = (o - t.y) / SIGMA;
            wx[i] = exp(-0.5 * ex * ex);
            wy[i] = exp(-0.5 * ey * ey);
            sx += wx[i];
            sy += wy[i];
        }
        if PAIRS {
            let size = vec2<f32>(textureDimensions(radiance));
            for (var j = 0; j < REACH; j++) {
                let wy2 = wy[2 * j] + wy[2 * j + 1];
                // The pair's texel centres lie at half pixels.
                let y = base.y + f32(2 * j - REACH + 1) + wy[2 * j + 1] / wy2 + 0.5;
                var row = 0.0;
                for (var i = 0; i < REACH; i++) {
                    let wx2 = wx[2 * i] + wx[2 * i + 1];
                    let x = base.x + f32(2 * i - REACH + 1) + wx[2 * i + 1] / wx2 + 0.5;
                    let uv = vec2<f32>(x, y) / size;
                    row += wx2 * textureSampleLevel(radiance, linear_sampler, uv, 0.0).x;
                }
                sum += wy2 * row;
            }
        } else {
            for (var j = 0; j < 2 * REACH; j++) {
                var row = 0.0;
                for (var i = 0; i < 2 * REACH; i++) {
                    row += wx[i] * texel(p + vec2<i32>(i - REACH + 1, j - REACH + 1), last);
                }
                sum += wy[j] * row;
            }
        }
        sum /= sx * sy;
    } else {
        let w = lagrange(src.x - base.x);
        let v = lagrange(src.y - base.y);
        for (var j = 0; j < 4; j++) {
            var row = 0.0;
            for (var i = 0; i < 4; i++) {
                row += w[i] * texel(p + vec2<i32>(i - 1, j - 1), last);
            }
            sum += v[j] * row;
        }
    }
    return vec4<f32>(sum, 0.0, 0.0, 1.0);
}

// The cubic Lagrange weights of the pixels at -1, 0, 1, 2 for a read at fraction t.
fn lagrange(t: f32) -> vec4<f32> {
    let a = t + 1.0;
    let b = t - 1.0;
    let c = t - 2.0;
    return vec4<f32>(-t * b * c / 6.0, a * b * c / 2.0, -a * t * c / 2.0, a * t * b / 6.0);
}

// The cubic B-spline's weights of the pixels at -1, 0, 1, 2 for a read at fraction t.
fn bspline(t: f32) -> vec4<f32> {
    let s = 1.0 - t;
    let t2 = t * t;
    let w0 = s * s * s / 6.0;
    let w3 = t2 * t / 6.0;
    let w1 = (3.0 * t2 * t - 6.0 * t2 + 4.0) / 6.0;
    return vec4<f32>(w0, w1, 1.0 - w0 - w1 - w3, w3);
}
