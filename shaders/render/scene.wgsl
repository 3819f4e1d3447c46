// ---------------------------------------------------------------------------------------------
// Scene data the integrators shade with (the BVH's own buffers are in shaders/bvh/).
// Rust twins: render::scene_data::{ShadeTri, GpuMaterial}.
// ---------------------------------------------------------------------------------------------
#define_import_path pathlab::render::scene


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
    // rgb: linear base colour; a: alpha.
    base_color: vec4<f32>,
    // rgb: emitted radiance; w: 1 when the emitter is two-sided.
    emission: vec4<f32>,
    // glTF metalness and perceptual roughness (the metal_rough BSDF; Lambert ignores them).
    metallic: f32,
    roughness: f32,
    // normalTexture.scale.
    normal_scale: f32,
    // Alpha: 0 for OPAQUE (alpha ignored), the cutoff for MASK, −1 for BLEND.
    alpha_cutoff: f32,
    // Texture slots (base colour, metallic-roughness, normal, emissive); 0xffffffff for none.
    textures: vec4<u32>,
}

#ifdef BVH_INT64
// The shading records read as two vec4<u64> each (8 components instead of ShadeTri's 16: on
// llvmpipe a storage load costs per component, and a 64-bit one counts once), where the BVH
// reads its own records so too (shader def BVH_INT64). The bytes are ShadeTri's.
struct ShadeTriBits {
    a: vec4<u64>,
    b: vec4<u64>,
}
@group(0) @binding(2) var<storage, read> shade_tris: array<ShadeTriBits>;

// The low and the high half of a 64-bit word (little-endian records), as bits and as an f32;
// the BVH's records (shaders/bvh/traverse.wgsl) are read with the same.
fn word_lo(x: u64) -> u32 {
    return u32(x & 0xfffffffflu);
}
fn word_hi(x: u64) -> u32 {
    return u32(x >> 32u);
}
fn word_lo_f32(x: u64) -> f32 {
    return bitcast<f32>(word_lo(x));
}
fn word_hi_f32(x: u64) -> f32 {
    return bitcast<f32>(word_hi(x));
}

// Triangle `i`'s shading record.
fn shade_tri(i: u32) -> ShadeTri {
    let a = shade_tris[i].a;
    let b = shade_tris[i].b;
    return ShadeTri(vec3<f32>(word_lo_f32(a.x), word_hi_f32(a.x), word_lo_f32(a.y)),
                    word_hi(a.y),
                    vec3<f32>(word_lo_f32(a.z), word_hi_f32(a.z), word_lo_f32(a.w)),
                    word_hi_f32(a.w),
                    vec3<f32>(word_lo_f32(b.x), word_hi_f32(b.x), word_lo_f32(b.y)),
                    word_hi_f32(b.y),
                    vec3<f32>(word_lo_f32(b.z), word_hi_f32(b.z), word_lo_f32(b.w)), 0u);
}

// Triangle `i`'s material index.
fn shade_material(i: u32) -> u32 {
    return word_hi(shade_tris[i].a.y);
}
#else
@group(0) @binding(2) var<storage, read> shade_tris: array<ShadeTri>;

// Triangle `i`'s shading record.
fn shade_tri(i: u32) -> ShadeTri {
    return shade_tris[i];
}

// Triangle `i`'s material index.
fn shade_material(i: u32) -> u32 {
    return shade_tris[i].material;
}
#endif
@group(0) @binding(3) var<storage, read> materials: array<Material>;

#ifdef PRIVATE_MATERIALS
// The scene's materials, copied once per invocation (load_materials): on llvmpipe a storage load
// is an emulated per-lane gather at every hit, where a small private array indexed per lane is
// cheaper. Only kernels that take several samples per invocation (the refill layout) of scenes
// with few materials have it (KernelOptions::private_materials).
const MATERIAL_COUNT: u32 = #{PRIVATE_MATERIALS}u;
var<private> materials_copy: array<Material, MATERIAL_COUNT>;
#endif

// Makes the private copy of the materials where the kernel has one (each entry point calls it
// after copying the parameters); nothing otherwise.
fn load_materials() {
#ifdef PRIVATE_MATERIALS
    for (var i = 0u; i < MATERIAL_COUNT; i++) {
        materials_copy[i] = materials[i];
    }
#endif
}

// Material `i`.
fn material_at(i: u32) -> Material {
#ifdef PRIVATE_MATERIALS
    return materials_copy[i];
#else
    return materials[i];
#endif
}

// The frame at a hit seen from direction `wo` (toward the viewer): both normals turned to the
// viewer's side, and whether that side is the front face (the one that emits). Where the
// interpolated shading normal faces away from the viewer (a silhouette of a smooth mesh) the
// geometric normal shades instead, so that the BSDF always sees wo above its horizon.
struct Frame {
    ng: vec3<f32>,
    ns: vec3<f32>,
    front: bool,
}

// The interpolated shading normal at barycentrics b = (u, v) (weights of the second and third
// corners; unit, as the file gives it: not yet turned to the viewer).
fn shading_normal(st: ShadeTri, b: vec2<f32>) -> vec3<f32> {
    return normalize((1.0 - b.x - b.y) * st.normal_a + b.x * st.normal_b + b.y * st.normal_c);
}

// The frame of a shading normal `n` (unit) on triangle `st` seen from `wo`.
fn orient_frame(st: ShadeTri, n: vec3<f32>, wo: vec3<f32>) -> Frame {
    let front = dot(st.ng, wo) > 0.0;
    let ng = select(-st.ng, st.ng, front);
    var ns = n;
    if dot(ns, ng) < 0.0 {
        ns = -ns;
    }
    if dot(ns, wo) <= 0.0 {
        ns = ng;
    }
    return Frame(ng, ns, front);
}

fn surface_frame(st: ShadeTri, b: vec2<f32>, wo: vec3<f32>) -> Frame {
    return orient_frame(st, shading_normal(st, b), wo);
}
