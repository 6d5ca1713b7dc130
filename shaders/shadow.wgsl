// Shadow-map depth pass: the scene's depth as the key light sees it (orthographic).

struct Globals {
    view_proj: mat4x4<f32>,
    light_view_proj: mat4x4<f32>,
    light_dir: vec4<f32>,
    camera_pos: vec4<f32>,
    // x: key irradiance, y: ambient irradiance, z: shadow-map texel size (uv), w: unused.
    lights: vec4<f32>,
    // Per material: albedo, specular, shininess, emitted radiance.
    materials: array<vec4<f32>, 8>,
    // Per material: x, the weight of the brushed (anisotropic) specular lobe.
    anisotropy: array<vec4<f32>, 8>,
};

@group(0) @binding(0) var<uniform> globals: Globals;

@vertex
fn vs_main(@location(0) position: vec3<f32>) -> @builtin(position) vec4<f32> {
    return globals.light_view_proj * vec4<f32>(position, 1.0);
}
