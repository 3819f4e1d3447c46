// ---------------------------------------------------------------------------------------------
// Scene data the integrators shade with (the BVH's own buffers are in shaders/bvh/).
// Rust twins: render::scene_data::{ShadeTri, GpuMaterial}.
// ---------------------------------------------------------------------------------------------

struct ShadeTri {
    n0: vec3<f32>,
    material: u32,
    n1: vec3<f32>,
    // Probability that light sampling picks this triangle (0 for non-emitters).
    light_pmf: f32,
    n2: vec3<f32>,
    area: f32,
    // Unit geometric normal; its side is the front face.
    ng: vec3<f32>,
    _pad: u32,
}

struct Material {
    base_color: vec4<f32>,
    // rgb: emitted radiance; w: 1 when the emitter is two-sided.
    emission: vec4<f32>,
}

@group(0) @binding(2) var<storage, read> shade_tris: array<ShadeTri>;
@group(0) @binding(3) var<storage, read> materials: array<Material>;
