// Lit pass: linear scene radiance (diffuse + Blinn-Phong specular) under the shadowed key
// light and the ambient light; emissive surfaces (the LEDs) add their own radiance.
// The output is linear and unclamped so that the sensor pass can saturate it. When
// something moves (`fs_moving`), a second target gets how far the surface moves along
// image x during the exposure, px (the motion pass smears by it). `Globals` is declared
// in shaders/common.wgsl, which the renderer prepends.

@group(0) @binding(0) var<uniform> globals: Globals;
@group(0) @binding(1) var shadow_map: texture_depth_2d;
@group(0) @binding(2) var shadow_sampler: sampler_comparison;

struct VsOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) tangent: vec3<f32>,
    @location(3) velocity_x: f32,
    // What is the same for every fragment of a triangle, looked up or computed once a
    // vertex: lavapipe runs a fragment stage per pixel and reads a uniform array at a
    // per-fragment index lane by lane, and the frame's bytes are the same either way.
    // The material's albedo, specular, shininess and emitted radiance.
    @location(4) @interpolate(flat) material: vec4<f32>,
    // The weight of its brushed (anisotropic) specular lobe.
    @location(5) @interpolate(flat) anisotropy: f32,
    // The direction towards the key light.
    @location(6) @interpolate(flat) light: vec3<f32>,
};

@vertex
fn vs_main(
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) tangent: vec3<f32>,
    @location(3) material: u32,
    @location(4) velocity_x: f32,
) -> VsOut {
    var out: VsOut;
    out.clip = globals.view_proj * vec4<f32>(position, 1.0);
    out.world = position;
    out.normal = normal;
    out.tangent = tangent;
    out.velocity_x = velocity_x;
    out.material = globals.materials[material];
    out.anisotropy = globals.anisotropy[material].x;
    out.light = normalize(globals.light_dir.xyz);
    return out;
}

// Fraction of the key light reaching `world`: one bilinear comparison, which weighs the
// four nearest texels' tests (2x2 percentage-closer filtering). A 3x3 tent of four such
// taps cost a quarter of the frame on lavapipe for a penumbra one texel wider.
fn key_visibility(world: vec3<f32>, n: vec3<f32>) -> f32 {
    // A normal offset keeps flat surfaces from shadowing themselves (acne).
    let p = globals.light_view_proj * vec4<f32>(world + n * 0.3, 1.0);
    // The light's projection is orthographic (w = 1 exactly), and a division a
    // fragment costs lavapipe a sixteenth of the lit pass.
    let ndc = p.xyz;
    let uv = vec2<f32>(ndc.x * 0.5 + 0.5, 0.5 - ndc.y * 0.5);
    let depth = ndc.z - 0.0005;
    let lit = textureSampleCompareLevel(shadow_map, shadow_sampler, uv, depth);
    let outside = uv.x < 0.0 || uv.x > 1.0 || uv.y < 0.0 || uv.y > 1.0;
    return select(lit, 1.0, outside);
}

// The printed face of the frame's calibration target (src/render/mesh.rs `TargetPrint`):
// a sensor pixel integrates the light over its square, and four MSAA samples a pixel
// would step a print's edge by a quarter pixel, which biases a checker's corners by up to
// a tenth of a pixel. The print is therefore drawn as each pixel's exact dark share: the
// target plane seen through one pixel is affine to within 1e-4 px (the homography's
// curvature over a pixel), so the print's edges are straight lines across the pixel
// square and its share on their sides has a closed form. The points then lie where the
// renderer's camera projects them, to the detector's own precision.
const PRINT_MATERIAL: u32 = 9u;

// The share of the pixel square [-1/2, 1/2]^2 (offsets from its centre, px) where
// g . x <= d: the second antiderivative of the step, differenced at the square's corners.
fn half_plane_share(g: vec2<f32>, d: f32) -> f32 {
    let a = abs(g.x);
    let b = abs(g.y);
    let s = 0.5 * (a + b);
    if d >= s {
        return 1.0;
    }
    if d <= -s {
        return 0.0;
    }
    // A line along a pixel axis (and the 1e-3 rad round it, where the closed form
    // cancels in f32): the share across the other axis.
    if min(a, b) < 1e-3 * max(a, b) {
        return clamp(0.5 + d / max(a, b), 0.0, 1.0);
    }
    let u = 0.5 * (a - b);
    let q = vec4<f32>(max(d + s, 0.0), max(d + u, 0.0), max(d - u, 0.0), max(d - s, 0.0));
    let r = (q.x * q.x - q.y * q.y - q.z * q.z + q.w * q.w) / (2.0 * a * b);
    return clamp(r, 0.0, 1.0);
}

struct Polygon {
    p: array<vec2<f32>, 8>,
    n: u32,
};

// `poly` clipped to the side g . x <= d (Sutherland-Hodgman).
fn clip_polygon(poly: Polygon, g: vec2<f32>, d: f32) -> Polygon {
    var out: Polygon;
    out.n = 0u;
    var pts = poly.p;
    for (var i = 0u; i < poly.n; i++) {
        let a = pts[i];
        let b = pts[(i + 1u) % poly.n];
        let fa = dot(g, a) - d;
        let fb = dot(g, b) - d;
        if fa <= 0.0 {
            out.p[out.n] = a;
            out.n += 1u;
        }
        if (fa < 0.0 && fb > 0.0) || (fa > 0.0 && fb < 0.0) {
            out.p[out.n] = a + (b - a) * (fa / (fa - fb));
            out.n += 1u;
        }
    }
    return out;
}

// The share of the pixel square where both g1 . x <= d1 and g2 . x <= d2 (a corner of the
// print in the pixel): the square clipped by both lines, its area by the shoelace formula.
fn wedge_share(g1: vec2<f32>, d1: f32, g2: vec2<f32>, d2: f32) -> f32 {
    var square: Polygon;
    square.p[0] = vec2<f32>(-0.5, -0.5);
    square.p[1] = vec2<f32>(0.5, -0.5);
    square.p[2] = vec2<f32>(0.5, 0.5);
    square.p[3] = vec2<f32>(-0.5, 0.5);
    square.n = 4u;
    let c = clip_polygon(clip_polygon(square, g1, d1), g2, d2);
    var pts = c.p;
    var twice = 0.0;
    for (var i = 0u; i < c.n; i++) {
        let a = pts[i];
        let b = pts[(i + 1u) % c.n];
        twice += a.x * b.y - a.y * b.x;
    }
    return clamp(0.5 * abs(twice), 0.0, 1.0);
}

// Whether the checker's square (a, b) is dark (src/scene/target.rs `dark_squares_mm`:
// squares 0..=cols by 0..=rows, those whose indices sum to an even number).
fn square_dark(a: i32, b: i32) -> f32 {
    let cols = i32(globals.print_size.x);
    let rows = i32(globals.print_size.y);
    let inside = a >= 0 && a <= cols && b >= 0 && b <= rows;
    return select(0.0, 1.0, inside && (a + b) % 2 == 0);
}

// A checker's dark share of the pixel at target-plane point t (mm), whose offsets x (px)
// move it by (ju . x, jv . x): the nearest line of each family and their four quadrants.
fn checker_dark(t: vec2<f32>, ju: vec2<f32>, jv: vec2<f32>) -> f32 {
    let p = globals.print.y;
    let k = round(t / p);
    let du = k.x * p - t.x;
    let dv = k.y * p - t.y;
    let su = half_plane_share(ju, du);
    let sv = half_plane_share(jv, dv);
    var both = su * sv;
    if su > 0.0 && su < 1.0 && sv > 0.0 && sv < 1.0 {
        both = wedge_share(ju, du, jv, dv);
    }
    // Square a spans ((a - 1) p, a p): the line k p has square k below it, k + 1 above.
    let a = i32(k.x);
    let b = i32(k.y);
    return both * square_dark(a, b) + (su - both) * square_dark(a, b + 1)
        + (sv - both) * square_dark(a + 1, b)
        + (1.0 - su - sv + both) * square_dark(a + 1, b + 1);
}

// A dot grid's dark share of the pixel (as `checker_dark`): the nearest dot's edge, a
// straight line across the pixel (a dot of 10 px radius bows by 0.01 px over one).
fn dots_dark(t: vec2<f32>, ju: vec2<f32>, jv: vec2<f32>) -> f32 {
    let p = globals.print.y;
    let r = globals.print.z;
    let cols = globals.print_size.x;
    let rows = globals.print_size.y;
    // OpenCV's asymmetric grid: ((2j + i mod 2) p, i p); the nearest dot of the nearest
    // three rows.
    let row = round(t.y / p);
    var best = vec2<f32>(0.0, 0.0);
    var best_d = 3.4e38;
    for (var di = -1.0; di <= 1.0; di += 1.0) {
        let i = clamp(row + di, 0.0, rows - 1.0);
        let odd = i - 2.0 * floor(i / 2.0);
        let j = clamp(round((t.x / p - odd) / 2.0), 0.0, cols - 1.0);
        let c = vec2<f32>((2.0 * j + odd) * p, i * p);
        let d = distance(t, c);
        if d < best_d {
            best_d = d;
            best = c;
        }
    }
    if best_d < 1e-6 * p {
        return select(0.0, 1.0, r > 0.0);
    }
    let n = (t - best) / best_d;
    // The distance from the dot's centre moves by g . x across the pixel.
    let g = n.x * ju + n.y * jv;
    return half_plane_share(g, r - best_d);
}

// The print's albedo over the pixel centred at `frag` (px): light and dark mixed by the
// dark share (the radiance is linear in the albedo, and the light constant over a pixel).
fn print_albedo(frag: vec2<f32>) -> f32 {
    let h0 = globals.print_h[0].xyz;
    let h1 = globals.print_h[1].xyz;
    let h2 = globals.print_h[2].xyz;
    let q = vec3<f32>(frag, 1.0);
    let w = dot(h2, q);
    let t = vec2<f32>(dot(h0, q), dot(h1, q)) / w;
    let ju = (h0.xy - t.x * h2.xy) / w;
    let jv = (h1.xy - t.y * h2.xy) / w;
    var dark = 0.0;
    if globals.print.x == 1.0 {
        dark = checker_dark(t, ju, jv);
    } else if globals.print.x == 2.0 {
        dark = dots_dark(t, ju, jv);
    }
    return mix(globals.print_size.z, globals.print_size.w, dark);
}

// Whether the pipeline draws brushed surfaces (the pegs, the one material with an
// anisotropic lobe). lavapipe runs both sides of a branch, so the lobe's cost is paid
// only where the pipeline holds it: the other surfaces' pipeline leaves it out, which
// took 7 of a zone-1 frame's 109 M instructions (callgrind) off it. Their anisotropy is
// 0, where the lobe's mix gives the isotropic one exactly.
override BRUSHED: bool = true;

// Whether the pipeline looks the key light's shadow up. The surfaces that only receive
// shadows (the table's, belt's and rails' tops, the LEDs) are drawn where no caster's
// shadow can reach them by a pipeline without the lookup, which there returns 1 as the
// lookup would, and inside the screen rectangles of the casters' shadows by one with it
// (src/render/gpu/shadowed.rs).
override SHADOWED: bool = true;

// The radiance of a surface of diffuse albedo `albedo` (its material's, or the print's).
fn shade(in: VsOut, albedo: f32) -> f32 {
    let m = in.material;
    var n = normalize(in.normal);
    let v = normalize(globals.camera_pos.xyz - in.world);
    // Meshes are drawn double-sided: face the normal towards the viewer.
    if dot(n, v) < 0.0 {
        n = -n;
    }
    let l = in.light;
    let ndl = max(dot(n, l), 0.0);
    // Surfaces turned away from the key light need no shadow lookup.
    var vis = 0.0;
    if ndl > 0.0 {
        if SHADOWED {
            vis = key_visibility(in.world, n);
        } else {
            vis = 1.0;
        }
    }
    let key = globals.lights.x * vis;
    let h = normalize(l + v);
    let iso = pow(max(dot(n, h), 0.0), m.z);
    var lobe = iso;
    if BRUSHED {
        // Brushed metal: a Kajiya-Kay lobe around the brushing direction, so that the
        // highlight of a peg top depends on its orientation relative to the light.
        let t = normalize(in.tangent - n * dot(n, in.tangent) + vec3<f32>(1e-6, 0.0, 0.0));
        let th = dot(t, h);
        // pow(sqrt(1 - th^2), 2s) without the square root.
        let aniso = pow(max(1.0 - th * th, 0.0), m.z);
        lobe = mix(iso, aniso, in.anisotropy);
    }
    let spec = select(0.0, lobe, ndl > 0.0);
    return albedo * (globals.lights.y + key * ndl) + m.y * key * spec + m.w;
}

// Every surface but the printed target's face. The print is its own entry point
// (`fs_print`, drawn by its own pipeline): lavapipe runs both sides of a branch, so a
// test for the print's material here made every pixel of every frame pay for the
// print's clipping (three times the frame's cost).
@fragment
fn fs_main(in: VsOut) -> @location(0) vec4<f32> {
    let radiance = shade(in, in.material.x);
    return vec4<f32>(radiance, radiance, radiance, 1.0);
}

// The printed face of the frame's calibration target (material TargetPrint).
@fragment
fn fs_print(in: VsOut) -> @location(0) vec4<f32> {
    let radiance = shade(in, print_albedo(in.clip.xy));
    return vec4<f32>(radiance, radiance, radiance, 1.0);
}

struct Moving {
    @location(0) radiance: vec4<f32>,
    @location(1) smear: vec4<f32>,
};

@fragment
fn fs_moving(in: VsOut) -> Moving {
    return moving(in, shade(in, in.material.x));
}

@fragment
fn fs_print_moving(in: VsOut) -> Moving {
    return moving(in, shade(in, print_albedo(in.clip.xy)));
}

// The radiance and the smear of a moving frame's pixel.
fn moving(in: VsOut, radiance: f32) -> Moving {
    // The camera looks straight down, so a point at height z moving along world +x moves
    // along image +x at focal / (camera height - z) px per mm.
    let smear_px = in.velocity_x * globals.motion.x * globals.motion.y
        / (globals.camera_pos.z - in.world.z);
    var out: Moving;
    out.radiance = vec4<f32>(radiance, 0.0, 0.0, 1.0);
    out.smear = vec4<f32>(smear_px, 0.0, 0.0, 1.0);
    return out;
}
