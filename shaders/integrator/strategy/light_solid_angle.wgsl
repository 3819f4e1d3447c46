// ---------------------------------------------------------------------------------------------
// Strategy light-solid-angle: a light triangle chosen by power, then a direction uniform by its
// solid angle (Arvo 1995; src/integrator/strategy/light_solid_angle.rs).
// ---------------------------------------------------------------------------------------------
#define_import_path pathlab::strategy

#import pathlab::render::common::offset_ray
#import pathlab::render::scene::material_at
#import pathlab::render::lights::{light_at, light_shade, pick_light}
#import pathlab::sampler::{Sampler, sampler_next_2d}
#import pathlab::trace::trace_any
#import pathlab::warp::warp_spherical_triangle

// A direction uniform by the solid angle of a light triangle chosen by power (Arvo's spherical
// triangle sampling): estimate L_e V cos θ_x Ω / pmf.
fn light_solid_angle(x: vec3<f32>, ns: vec3<f32>, ng: vec3<f32>, u: vec4<f32>, rays: ptr<function, u32>) -> vec3<f32> {
    let li = pick_light(u.xy);
    let light = light_at(li);
    let st = light_shade(li);
    let mat = material_at(st.material);
    let a = normalize(light.corner - x);
    let b = normalize(light.corner + light.edge_a - x);
    let c = normalize(light.corner + light.edge_b - x);
    let smp = warp_spherical_triangle(u.zw, a, b, c);
    let wi = smp.xyz;
    let cos_x = dot(ns, wi);
    var cos_l = -dot(st.ng, wi);
    if mat.emission.w > 0.0 {
        cos_l = abs(cos_l);
    }
    if !(smp.w > 0.0) || cos_x <= 0.0 || dot(ng, wi) <= 0.0 || cos_l <= 0.0 {
        return vec3<f32>(0.0);
    }
    // The light point: where the direction meets the light's plane.
    let t = dot(light.corner - x, st.ng) / dot(wi, st.ng);
    if !(t > 0.0) {
        return vec3<f32>(0.0);
    }
    let y = x + wi * t;
    let y_off = offset_ray(y, select(-st.ng, st.ng, dot(st.ng, wi) < 0.0));
    *rays += 1u;
    if trace_any(x, y_off - x, 1.0) {
        return vec3<f32>(0.0);
    }
    return mat.emission.xyz * (cos_x * smp.w / st.light_pmf);
}

// One-sample estimate of ∫ f L_e V cos θ dω at x (offset), with shading normal `ns` and
// geometric normal `ng` on the side the camera ray arrived from.
fn incident(x: vec3<f32>, ns: vec3<f32>, ng: vec3<f32>, f: vec3<f32>, s: ptr<function, Sampler>, rays: ptr<function, u32>) -> vec3<f32> {
    let u = vec4<f32>(sampler_next_2d(s), sampler_next_2d(s));
    return f * light_solid_angle(x, ns, ng, u, rays);
}
