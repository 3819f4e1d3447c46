// ---------------------------------------------------------------------------------------------
// Next-event estimation on triangle area lights: pick a light by power (alias table, O(1)),
// then a point uniformly by area. Rust twin of `Light`: render::scene_data::GpuLight. Every
// light kind returns a `LightSample` (render::common): the integrator evaluates its BSDF in the
// sample's direction and weighs the two strategies (multiple importance sampling).
//
// Without the shader def AREA_LIGHTS (a scene with no emissive triangles) no light buffer is
// bound and no light sampling is compiled: `light_pdf` and `direct_light` are then 0, and paths
// still pick up the emission they hit (there is none to hit).
//
// The cosine at the shading point must be positive for a sample (these BSDFs only reflect), so
// the shadow ray of a light behind the surface is never traced.
// ---------------------------------------------------------------------------------------------
#define_import_path pathlab::render::lights

#import pathlab::render::common::{params, offset_ray, max3, F32_MAX, LightSample}
#import pathlab::render::scene::{ShadeTri, shade_tri, material_at}
#import pathlab::render::material::surface_emission
#import pathlab::trace::trace_any
#ifdef ENV_MAP
#import pathlab::light::environment::{env_sample, EnvSample}
#endif
#ifdef PUNCTUAL
#import pathlab::light::punctual::direct_punctual
#endif

#ifdef AREA_LIGHTS
struct Light {
    // The triangle's first corner and its two edges from it.
    corner: vec3<f32>,
    tri: u32,
    edge_a: vec3<f32>,
    // Alias method: keep this light when the second uniform is below `threshold`.
    threshold: f32,
    edge_b: vec3<f32>,
    alias_index: u32,
}

@group(0) @binding(4) var<storage, read> lights: array<Light>;

#ifdef CONST_LIGHTS
// Scenes of at most MAX_CONST_LIGHTS area lights (src/render/kernel.rs) read each light's
// record and its triangle's shading record from constants the host generates (brute_light in
// pathlab::trace::brute_data, a chain of selects over the lights; each ray caster provides
// brute_light_record) instead of the light and ShadeTri buffers: on llvmpipe those loads are
// per-lane gathers of 12 and 8 to 16 components at every light sample.
#import pathlab::trace::brute_light_record
#endif

// Light `i` of the light table.
fn light_at(i: u32) -> Light {
#ifdef CONST_LIGHTS
    let r = brute_light_record(i);
    return Light(r[0].xyz, u32(r[0].w), r[1].xyz, r[1].w, r[2].xyz, u32(r[2].w));
#else
    return lights[i];
#endif
}

// The shading record of light `i`'s triangle.
fn light_shade(i: u32) -> ShadeTri {
#ifdef CONST_LIGHTS
    let r = brute_light_record(i);
    return ShadeTri(r[3].xyz, u32(r[3].w), r[4].xyz, r[4].w, r[5].xyz, r[5].w, r[6].xyz, 0u);
#else
    return shade_tri(lights[i].tri);
#endif
}

// Solid-angle pdf of light sampling having produced the emitter point hit at distance `dist`
// along a unit direction, where `cos_l` is the cosine at the emitter.
fn light_pdf(st: ShadeTri, dist: f32, cos_l: f32) -> f32 {
#ifdef LIGHT_CHOICE
    // Next-event estimation picks the area lights with the probability the other kinds leave.
    return (1.0 - params.env_light_prob - params.punctual_prob) * st.light_pmf * dist * dist / (cos_l * st.area);
#else
    return st.light_pmf * dist * dist / (cos_l * st.area);
#endif
}

// A light by power from two uniforms (the alias method).
fn pick_light(u: vec2<f32>) -> u32 {
    let n = params.light_count;
    var li = min(u32(u.x * f32(n)), n - 1u);
#ifdef CONST_LIGHTS
    let l = light_at(li);
    if u.y >= l.threshold {
        li = l.alias_index;
    }
#else
    if u.y >= lights[li].threshold {
        li = lights[li].alias_index;
    }
#endif
    return li;
}

// A light point for `x` (already offset) with shading normal `ns` and geometric normal `ng`,
// both on the side the path arrived from: Le / pdf in solid angle, and that pdf, with its
// shadow ray (unoccluded: next_event traces it). `u` holds four uniforms.
fn direct_light(x: vec3<f32>, ns: vec3<f32>, ng: vec3<f32>, u: vec4<f32>) -> LightSample {
    var none: LightSample;
    let li = pick_light(u.xy);
    let light = light_at(li);
    let su = sqrt(u.z);
    let y = light.corner + light.edge_a * (su * (1.0 - u.w)) + light.edge_b * (su * u.w);
    let st = light_shade(li);
    let d = y - x;
    let dist2 = dot(d, d);
    let dist = sqrt(dist2);
    let wi = d / dist;
    let cos_x = dot(ns, wi);
    if cos_x <= 0.0 || dot(ng, wi) <= 0.0 || !(dist2 > 0.0) {
        return none;
    }
    let mat = material_at(st.material);
    var cos_l = -dot(st.ng, wi);
    if mat.emission.w > 0.0 {
        cos_l = abs(cos_l);
    }
    if cos_l <= 0.0 {
        return none;
    }
    let pdf_l = light_pdf(st, dist, cos_l);
    // The shadow ray ends just before the light: its end is pulled back toward x.
    let y_off = offset_ray(y, select(-st.ng, st.ng, dot(st.ng, wi) < 0.0));
    // The point's barycentrics (weights of the second and third corners): the emissive texture.
    let b = vec2<f32>(su * (1.0 - u.w), su * u.w);
    return LightSample(wi, pdf_l, surface_emission(light.tri, mat, b) / pdf_l, 1.0, y_off - x);
}
#else
fn light_pdf(st: ShadeTri, dist: f32, cos_l: f32) -> f32 {
    return 0.0;
}

fn direct_light(x: vec3<f32>, ns: vec3<f32>, ng: vec3<f32>, u: vec4<f32>) -> LightSample {
    var none: LightSample;
    return none;
}
#endif

#ifdef ENV_MAP
// Light from the environment map at `x` by one sample of its distribution (the map's share of
// next-event estimation included in the density).
fn direct_env(x: vec3<f32>, ns: vec3<f32>, ng: vec3<f32>, u: vec4<f32>) -> LightSample {
    var none: LightSample;
    let e = env_sample(u);
    let cos_x = dot(ns, e.dir);
    if e.pdf <= 0.0 || cos_x <= 0.0 || dot(ng, e.dir) <= 0.0 {
        return none;
    }
    let pdf_l = params.env_light_prob * e.pdf;
    return LightSample(e.dir, pdf_l, e.radiance / pdf_l, F32_MAX, e.dir);
}
#endif

// The light sample of next-event estimation over every light the kernel has, its shadow ray
// not yet traced. With several kinds (shader def
// LIGHT_CHOICE: an environment map or punctual lights), the first uniform picks the map with
// probability env_light_prob, the punctual lights with punctual_prob, else the area lights (by
// power, src/light/mod.rs), and is reused, rescaled, by the kind chosen.
fn pick_light_sample(x: vec3<f32>, p: vec3<f32>, ns: vec3<f32>, ng: vec3<f32>, u: vec4<f32>) -> LightSample {
#ifdef LIGHT_CHOICE
    let pe = params.env_light_prob;
    let pp = params.punctual_prob;
#ifdef ENV_MAP
    if u.x < pe {
        return direct_env(x, ns, ng, vec4<f32>(u.x / pe, u.yzw));
    }
#endif
#ifdef PUNCTUAL
    if u.x < pe + pp {
        return direct_punctual(x, p, ns, ng, vec2<f32>(min((u.x - pe) / pp, 0.99999994), u.y));
    }
#endif
#ifdef AREA_LIGHTS
    return direct_light(x, ns, ng, vec4<f32>(min((u.x - pe - pp) / (1.0 - pe - pp), 0.99999994), u.yzw));
#else
    var none: LightSample;
    return none;
#endif
#else
    return direct_light(x, ns, ng, u);
#endif
}

// Next-event estimation: a light sample (pick_light_sample) with its shadow ray traced, in one
// place for every kind of light. Counts the shadow ray in `rays`.
fn next_event(x: vec3<f32>, p: vec3<f32>, ns: vec3<f32>, ng: vec3<f32>, u: vec4<f32>, rays: ptr<function, u32>) -> LightSample {
    var ls = pick_light_sample(x, p, ns, ng, u);
    if max3(ls.li) > 0.0 {
        *rays += 1u;
        if trace_any(x, ls.shadow, ls.shadow_t) {
            ls.li = vec3<f32>(0.0);
        }
    }
    return ls;
}

// Whether the kernel has any light to sample.
fn has_lights() -> bool {
#ifdef LIGHT_CHOICE
    return true;
#else
    return params.light_count > 0u;
#endif
}
