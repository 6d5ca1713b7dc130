// Lens distortion: the lit (or smeared) radiance is what a distortion-free pinhole sees;
// the lens moves each point of it by Brown-Conrady's model (OpenCV's k1, k2, p1, p2 on
// normalised coordinates, src/render/camera.rs `distort`). Each output pixel takes the
// radiance where its centre came from: its normalised point undistorted by OpenCV's
// fixed-point iteration (`undistort` there), read bilinearly. Beyond the frame's edge
// (a barrel lens's corners look a few pixels past it) the edge pixel is repeated.
// Where each pixel came from depends on the lens alone, so `fs_map` draws it once per
// lens and frame size into a map that `fs_main` reads every frame: the iteration costs
// more than the rest of the pass on lavapipe.
// The renderer writes the lens's constants in place of the line `// DISTORTION`:
// K (k1, k2, p1, p2), FOCAL (px) and CENTRE (the principal point, px).
// The vertex stage `vs_main` is shaders/full_screen.wgsl, which the renderer prepends.

@group(0) @binding(0) var radiance: texture_2d<f32>;
// The map `fs_map` drew: where each pixel's radiance came from, px.
@group(0) @binding(2) var came_from: texture_2d<f32>;

// DISTORTION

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

fn texel(p: vec2<i32>, last: vec2<i32>) -> f32 {
    return textureLoad(radiance, clamp(p, vec2<i32>(0, 0), last), 0).x;
}

@fragment
fn fs_main(@builtin(position) frag: vec4<f32>) -> @location(0) vec4<f32> {
    let s = textureLoad(came_from, vec2<i32>(frag.xy), 0).xy;
    let base = floor(s);
    let f = s - base;
    let p = vec2<i32>(base);
    let last = vec2<i32>(textureDimensions(radiance)) - vec2<i32>(1, 1);
    let top = mix(texel(p, last), texel(p + vec2<i32>(1, 0), last), f.x);
    let bottom = mix(texel(p + vec2<i32>(0, 1), last), texel(p + vec2<i32>(1, 1), last), f.x);
    return vec4<f32>(mix(top, bottom, f.y), 0.0, 0.0, 1.0);
}
