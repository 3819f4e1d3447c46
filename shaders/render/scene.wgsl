// ---------------------------------------------------------------------------------------------
// Scene data the integrators shade with (the BVH's own buffers are in shaders/bvh/).
// Rust twins: render::scene_data::{ShadeTri, GpuMaterial}.
// ---------------------------------------------------------------------------------------------
#define_import_path pathlab::render::scene

#import pathlab::trace::Hit

struct ShadeTri {
    // Shading normals at the three corners.
    normal_a: vec3<f32>,
    material: u32,
    normal_b: vec3<f32>,
    // Probability that light sampling picks this triangle (0 for non-emitters).
    light_pmf: f32,
    normal_c: vec3<f32>,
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

// The frame at a hit seen from direction `wo` (toward the viewer): both normals turned to the
// viewer's side, and whether that side is the front face (the one that emits).
struct Frame {
    ng: vec3<f32>,
    ns: vec3<f32>,
    front: bool,
}

fn surface_frame(st: ShadeTri, hit: Hit, wo: vec3<f32>) -> Frame {
    let front = dot(st.ng, wo) > 0.0;
    let ng = select(-st.ng, st.ng, front);
    var ns = normalize((1.0 - hit.u - hit.v) * st.normal_a + hit.u * st.normal_b + hit.v * st.normal_c);
    if dot(ns, ng) < 0.0 {
        ns = -ns;
    }
    return Frame(ng, ns, front);
}
