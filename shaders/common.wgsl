// The frame's uniforms, prepended to the shadow and the lit pass (the renderer
// concatenates the sources, WGSL having no include). `Globals` in
// src/render/gpu/uniforms.rs writes them: its unit test holds the two layouts equal.

struct Globals {
    view_proj: mat4x4<f32>,
    light_view_proj: mat4x4<f32>,
    light_dir: vec4<f32>,
    camera_pos: vec4<f32>,
    // x: key irradiance, y: ambient irradiance, z: shadow-map texel size (uv), w: unused.
    lights: vec4<f32>,
    // Per material: albedo, specular, shininess, emitted radiance.
    materials: array<vec4<f32>, 10>,
    // Per material: x, the weight of the brushed (anisotropic) specular lobe.
    anisotropy: array<vec4<f32>, 10>,
    // x: the exposure (shutter) time, s; y: the focal length, px.
    motion: vec4<f32>,
    // The frame's calibration target (its face is the material TargetPrint): the rows
    // (xyz) of the homography from the pinhole image's pixel coordinates to the target
    // plane's, mm.
    print_h: array<vec4<f32>, 3>,
    // x: pattern (0 none, 1 checker, 2 dot grid), y: pitch, mm, z: dot radius, mm.
    print: vec4<f32>,
    // x: points a row, y: rows of points, z: light albedo, w: dark albedo.
    print_size: vec4<f32>,
};
