// ---------------------------------------------------------------------------------------------
// glTF alpha modes for every ray (camera, bounce and shadow rays alike) when the scene has a
// MASK or BLEND material (shader def ALPHA): the ray casters (shaders/bvh/) walk a ray's hits
// in closest-hit order and ask this of each until one counts (at most ALPHA_MAX_LAYERS cut-out
// layers; the next is then taken as opaque). alpha = baseColorFactor.a × baseColorTexture.a × COLOR_0.a at the hit.
//   OPAQUE (alpha_cutoff 0): every hit counts; alpha is ignored.
//   MASK (alpha_cutoff c > 0): the hit counts where alpha ≥ c, else the surface is not there.
//   BLEND (alpha_cutoff −1): stochastic transparency — the hit counts with probability alpha,
//     decided by a hash of the ray and the triangle, so the light passing a surface is 1 − alpha
//     of what reaches it in expectation (unbiased), and one ray decides once per triangle.
// ---------------------------------------------------------------------------------------------
#define_import_path pathlab::render::alpha

#import pathlab::render::scene::{shade_material, material_at}
#import pathlab::sampler::hash::{pcg4d, u32_to_unit}
#ifdef TEXTURE_COLOR
#import pathlab::texture::attributes::surface_color
#endif
#ifdef TEXTURES
#import pathlab::texture::texture_slot_alpha_at
#endif

const ALPHA_MAX_LAYERS: u32 = 64u;

fn alpha_hit_counts(tri: u32, u: f32, v: f32, org: vec3<f32>, dir: vec3<f32>) -> bool {
    let mat = material_at(shade_material(tri));
    let cutoff = mat.alpha_cutoff;
    if cutoff == 0.0 {
        return true;
    }
    var alpha = mat.base_color.w;
    let b = vec2<f32>(u, v);
#ifdef TEXTURE_COLOR
    alpha *= surface_color(tri, b).w;
#endif
#ifdef TEXTURES
    alpha *= texture_slot_alpha_at(mat.textures.x, tri, b);
#endif
    if cutoff > 0.0 {
        return alpha >= cutoff;
    }
    let o = bitcast<vec3<u32>>(org);
    let d = bitcast<vec3<u32>>(dir);
    let h = pcg4d(vec4<u32>(o.x ^ d.z, o.y ^ (d.x * 0x9e3779b9u), o.z ^ (d.y * 0x85ebca6bu), tri));
    return u32_to_unit(h.x) < alpha;
}
