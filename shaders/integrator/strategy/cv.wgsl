// ---------------------------------------------------------------------------------------------
// Strategy cv (irradiance): control variate. The closed-form unoccluded irradiance of every light
// triangle (Lambert's formula) plus a light-area estimate of the visible minus the unoccluded
// part (src/integrator/strategy/cv.rs).
// ---------------------------------------------------------------------------------------------
#define_import_path pathlab::strategy

#import pathlab::render::common::params
#import pathlab::render::scene::material_at
#import pathlab::render::lights::{light_at, light_shade}
#import pathlab::integrator::incident::light_area_sample
#import pathlab::sampler::{Sampler, sampler_next_2d}

// ∫ cos θ dω over the part of triangle (p0, p1, p2) above the horizon of (x, n): the triangle,
// relative to x, is clipped to n · p ≥ 0 (Sutherland–Hodgman, at most four corners), then
// Σ Θ_i (n · γ̂_i) / 2 over its edges (render's Rust reference: scene::builtin::polygon_irradiance).
// The sign of the sum only says which way the corners run as seen from x, hence the abs.
fn lambert_triangle(x: vec3<f32>, n: vec3<f32>, p0: vec3<f32>, p1: vec3<f32>, p2: vec3<f32>) -> f32 {
    var tri = array<vec3<f32>, 3>(p0 - x, p1 - x, p2 - x);
    var poly: array<vec3<f32>, 4>;
    var m = 0u;
    for (var i = 0u; i < 3u; i++) {
        let p = tri[i];
        let q = tri[(i + 1u) % 3u];
        let dp = dot(n, p);
        let dq = dot(n, q);
        if dp >= 0.0 && m < 4u {
            poly[m] = p;
            m++;
        }
        if (dp >= 0.0) != (dq >= 0.0) && m < 4u {
            poly[m] = p + (q - p) * (dp / (dp - dq));
            m++;
        }
    }
    var sum = 0.0;
    for (var i = 0u; i < m; i++) {
        let a = poly[i];
        let b = poly[(i + 1u) % m];
        let g = cross(b, a);
        let len = length(g);
        if len > 0.0 {
            sum += atan2(len, dot(a, b)) * dot(n, g / len);
        }
    }
    return 0.5 * abs(sum);
}

// E_unoccluded(x) in closed form, summed over every light triangle that faces x.
fn unoccluded_irradiance(x: vec3<f32>, ns: vec3<f32>) -> vec3<f32> {
    var e = vec3<f32>(0.0);
    for (var i = 0u; i < params.light_count; i++) {
        let light = light_at(i);
        let st = light_shade(i);
        let mat = material_at(st.material);
        if dot(x - light.corner, st.ng) > 0.0 || mat.emission.w > 0.0 {
            let p1 = light.corner + light.edge_a;
            let p2 = light.corner + light.edge_b;
            e += mat.emission.xyz * lambert_triangle(x, ns, light.corner, p1, p2);
        }
    }
    return e;
}

// One-sample estimate of ∫ f L_e V cos θ dω at x (offset), with shading normal `ns` and
// geometric normal `ng` on the side the camera ray arrived from.
fn incident(x: vec3<f32>, ns: vec3<f32>, ng: vec3<f32>, f: vec3<f32>, s: ptr<function, Sampler>, rays: ptr<function, u32>) -> vec3<f32> {
    let u = vec4<f32>(sampler_next_2d(s), sampler_next_2d(s));
    // E = E_unoccluded + (E_visible − E_unoccluded): the estimate of the difference is
    // −L_e cos/pdf for a blocked light point and 0 for a visible one.
    let l = light_area_sample(x, ns, ng, u, rays);
    return f * (unoccluded_irradiance(x, ns) - select(l.value, vec3<f32>(0.0), l.visible));
}
