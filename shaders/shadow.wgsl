// Shadow-map depth pass: the scene's depth as the key light sees it (orthographic).
// `Globals` is declared in shaders/common.wgsl, which the renderer prepends.

@group(0) @binding(0) var<uniform> globals: Globals;

@vertex
fn vs_main(@location(0) position: vec3<f32>) -> @builtin(position) vec4<f32> {
    return globals.light_view_proj * vec4<f32>(position, 1.0);
}
