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
    @location(3) @interpolate(flat) material: u32,
    @location(4) velocity_x: f32,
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
    out.material = material;
    out.velocity_x = velocity_x;
    return out;
}

// Fraction of the key light reaching `world`: one bilinear comparison, which weighs the
// four nearest texels' tests (2x2 percentage-closer filtering). A 3x3 tent of four such
// taps cost a quarter of the frame on lavapipe for a penumbra one texel wider.
fn key_visibility(world: vec3<f32>, n: vec3<f32>) -> f32 {
    // A normal offset keeps flat surfaces from shadowing themselves (acne).
    let p = globals.light_view_proj * vec4<f32>(world + n * 0.3, 1.0);
    let ndc = p.xyz / p.w;
    let uv = vec2<f32>(ndc.x * 0.5 + 0.5, 0.5 - ndc.y * 0.5);
    let depth = ndc.z - 0.0005;
    let lit = textureSampleCompareLevel(shadow_map, shadow_sampler, uv, depth);
    let outside = uv.x < 0.0 || uv.x > 1.0 || uv.y < 0.0 || uv.y > 1.0;
    return select(lit, 1.0, outside);
}

fn shade(in: VsOut) -> f32 {
    let m = globals.materials[in.material];
    var n = normalize(in.normal);
    let v = normalize(globals.camera_pos.xyz - in.world);
    // Meshes are drawn double-sided: face the normal towards the viewer.
    if dot(n, v) < 0.0 {
        n = -n;
    }
    let l = normalize(globals.light_dir.xyz);
    let ndl = max(dot(n, l), 0.0);
    // Surfaces turned away from the key light need no shadow lookup.
    var vis = 0.0;
    if ndl > 0.0 {
        vis = key_visibility(in.world, n);
    }
    let key = globals.lights.x * vis;
    let h = normalize(l + v);
    let iso = pow(max(dot(n, h), 0.0), m.z);
    // Brushed metal: a Kajiya-Kay lobe around the brushing direction, so that the
    // highlight of a peg top depends on its orientation relative to the light.
    let t = normalize(in.tangent - n * dot(n, in.tangent) + vec3<f32>(1e-6, 0.0, 0.0));
    let th = dot(t, h);
    // pow(sqrt(1 - th^2), 2s) without the square root.
    let aniso = pow(max(1.0 - th * th, 0.0), m.z);
    let a = globals.anisotropy[in.material].x;
    let spec = select(0.0, mix(iso, aniso, a), ndl > 0.0);
    return m.x * (globals.lights.y + key * ndl) + m.y * key * spec + m.w;
}

@fragment
fn fs_main(in: VsOut) -> @location(0) vec4<f32> {
    let radiance = shade(in);
    return vec4<f32>(radiance, radiance, radiance, 1.0);
}

struct Moving {
    @location(0) radiance: vec4<f32>,
    @location(1) smear: vec4<f32>,
};

@fragment
fn fs_moving(in: VsOut) -> Moving {
    let radiance = shade(in);
    // The camera looks straight down, so a point at height z moving along world +x moves
    // along image +x at focal / (camera height - z) px per mm.
    let smear_px = in.velocity_x * globals.motion.x * globals.motion.y
        / (globals.camera_pos.z - in.world.z);
    var out: Moving;
    out.radiance = vec4<f32>(radiance, 0.0, 0.0, 1.0);
    out.smear = vec4<f32>(smear_px, 0.0, 0.0, 1.0);
    return out;
}
