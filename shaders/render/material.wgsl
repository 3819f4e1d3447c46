// ---------------------------------------------------------------------------------------------
// What a surface is at a hit: its frame (with the normal map applied) and the BSDF parameters
// and emission of its material there, textures and vertex colours included. glTF 2.0's rules:
// base colour = baseColorFactor × baseColorTexture (sRGB, decoded) × COLOR_0; metallic and
// roughness = their factors × the metallicRoughnessTexture's B and G channels; emission =
// emissive factor (× strength) × emissiveTexture (sRGB); the normal texture turns the shading
// normal in the tangent frame (x, y scaled by normalTexture.scale). Occlusion maps are not used.
//
// Shader defs: TEXTURES (bindings 7 and 8, shaders/texture/sample.wgsl), SURFACE_ATTRIBUTES
// (binding 9: texture coordinates, COLOR_0 and tangents, shaders/texture/attributes.wgsl, with
// its own defs TEXTURE_UV1, TEXTURE_COLOR, TEXTURE_TANGENT). Without them a surface is its
// material's factors, as before textures existed.
// ---------------------------------------------------------------------------------------------
#define_import_path pathlab::render::material

#import pathlab::render::scene::{ShadeTri, Material, Frame, orient_frame, shading_normal}
#import pathlab::trace::Hit
#ifdef SURFACE_ATTRIBUTES
#import pathlab::texture::attributes::{surface_color, surface_tangent}
#endif
#ifdef TEXTURES
#import pathlab::texture::{texture_slot_sample_at, TEXTURE_NO_SLOT}
#endif

struct Surface {
    frame: Frame,
    base_color: vec3<f32>,
    metallic: f32,
    roughness: f32,
    emission: vec3<f32>,
}

// The material's emission at barycentrics b of triangle `tri` (emissive texture included).
fn surface_emission(tri: u32, mat: Material, b: vec2<f32>) -> vec3<f32> {
#ifdef TEXTURES
    return mat.emission.xyz * texture_slot_sample_at(mat.textures.w, tri, b).xyz;
#else
    return mat.emission.xyz;
#endif
}

// The surface at `hit` on triangle `st` with material `mat`, seen from direction `wo`.
fn surface_at(st: ShadeTri, mat: Material, hit: Hit, wo: vec3<f32>) -> Surface {
    let b = vec2<f32>(hit.u, hit.v);
    var n = shading_normal(st, b);
    var base = mat.base_color.xyz;
    var metallic = mat.metallic;
    var roughness = mat.roughness;
#ifdef TEXTURE_COLOR
    base *= surface_color(hit.tri, b).xyz;
#endif
#ifdef TEXTURES
    base *= texture_slot_sample_at(mat.textures.x, hit.tri, b).xyz;
    let mr = texture_slot_sample_at(mat.textures.y, hit.tri, b);
    metallic *= mr.z;
    roughness *= mr.y;
#ifdef TEXTURE_TANGENT
    if mat.textures.z != TEXTURE_NO_SLOT {
        let t4 = surface_tangent(hit.tri, b);
        // Gram–Schmidt against the interpolated normal; a triangle without tangents (zero)
        // keeps its normal.
        let t_raw = t4.xyz - n * dot(n, t4.xyz);
        let t_len2 = dot(t_raw, t_raw);
        if t_len2 > 1e-20 {
            let t = t_raw * inverseSqrt(t_len2);
            let bt = cross(n, t) * select(1.0, -1.0, t4.w < 0.0);
            let c = texture_slot_sample_at(mat.textures.z, hit.tri, b).xyz * 2.0 - 1.0;
            let m = t * (c.x * mat.normal_scale) + bt * (c.y * mat.normal_scale) + n * c.z;
            let m_len2 = dot(m, m);
            if m_len2 > 1e-20 {
                n = m * inverseSqrt(m_len2);
            }
        }
    }
#endif
#endif
    let frame = orient_frame(st, n, wo);
    return Surface(frame, base, clamp(metallic, 0.0, 1.0), clamp(roughness, 0.0, 1.0), surface_emission(hit.tri, mat, b));
}
