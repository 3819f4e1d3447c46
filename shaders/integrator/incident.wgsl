// ---------------------------------------------------------------------------------------------
// What the direct-lighting strategies share (shaders/integrator/strategy/): estimators of the
// light arriving at a surface point straight from the emitters, ∫ f L_e(y → x) V cos θ dω for a
// constant (Lambertian) f: f = albedo / π gives reflected direct light, f = 1 the irradiance.
// Each strategy is its own module implementing pathlab::strategy (`incident`); these are the
// pieces several of them use.
// ---------------------------------------------------------------------------------------------
#define_import_path pathlab::integrator::incident

#import pathlab::render::common::{params, F32_MAX, MISS, INV_PI, offset_ray, onb, power_heuristic}
#import pathlab::render::scene::material_at
#import pathlab::render::lights::{light_at, light_shade, light_pdf, pick_light}
#import pathlab::sampler::{Sampler, sampler_next_2d}
#import pathlab::trace::{trace_closest, trace_any, hit_shade}
#import pathlab::warp::{warp_cosine_hemisphere, warp_uniform_triangle}

// Balance heuristic weight of a strategy with pdf `a` against one with pdf `b`.
fn balance_heuristic(a: f32, b: f32) -> f32 {
    return select(0.0, a / (a + b), a > 0.0);
}

// ---------------------------------------------------------------------------------------------
// The Lambertian BSDF's sampling interface: cosine-weighted directions about the shading normal.
// ---------------------------------------------------------------------------------------------

struct BsdfSample {
    wi: vec3<f32>,
    pdf: f32,
}

fn bsdf_sample(ns: vec3<f32>, u: vec2<f32>) -> BsdfSample {
    let wi = onb(ns) * warp_cosine_hemisphere(u);
    return BsdfSample(wi, bsdf_pdf(ns, wi));
}

fn bsdf_pdf(ns: vec3<f32>, wi: vec3<f32>) -> f32 {
    return max(dot(wi, ns), 0.0) * INV_PI;
}

// ---------------------------------------------------------------------------------------------
// Following a sampled direction to the emitter it reaches
// ---------------------------------------------------------------------------------------------

struct Arrival {
    // Radiance emitted toward x by the first surface along the ray (0 unless an emitter faces x).
    le: vec3<f32>,
    // Solid-angle pdf with which light-area sampling picks that point (0 for non-lights).
    pdf_light: f32,
}

fn arrival(x: vec3<f32>, wi: vec3<f32>, rays: ptr<function, u32>) -> Arrival {
    *rays += 1u;
    let hit = trace_closest(x, wi, F32_MAX);
    if hit.tri == MISS {
        return Arrival(vec3<f32>(0.0), 0.0);
    }
    let st = hit_shade(hit);
    let mat = material_at(st.material);
    let cos_l = -dot(st.ng, wi);
    if !(cos_l > 0.0 || mat.emission.w > 0.0) {
        return Arrival(vec3<f32>(0.0), 0.0);
    }
    var pdf_l = 0.0;
    if st.light_pmf > 0.0 {
        pdf_l = light_pdf(st, hit.t, abs(cos_l));
    }
    return Arrival(mat.emission.xyz, pdf_l);
}

// Estimate of ∫ L cos dω from one direction `wi` drawn with solid-angle pdf `pdf`.
fn directional(x: vec3<f32>, ns: vec3<f32>, ng: vec3<f32>, wi: vec3<f32>, pdf: f32, rays: ptr<function, u32>) -> vec3<f32> {
    let cos_i = dot(wi, ns);
    if cos_i <= 0.0 || dot(wi, ng) <= 0.0 || !(pdf > 0.0) {
        return vec3<f32>(0.0);
    }
    return arrival(x, wi, rays).le * (cos_i / pdf);
}

// ---------------------------------------------------------------------------------------------
// Light sampling: a light triangle by power (alias table), then a point on it
// ---------------------------------------------------------------------------------------------

struct LightSample {
    // L_e cos θ_x / pdf, visibility not included; 0 when the point cannot light x (below the
    // shading horizon, or x behind a one-sided emitter).
    value: vec3<f32>,
    // Solid-angle pdf of the sample, and its direction.
    pdf: f32,
    wi: vec3<f32>,
    // Above the geometric horizon too, and no occluder between x and the light point.
    visible: bool,
}

// A light point uniform by area on a light chosen by power; `u` holds four uniforms. Counts its
// shadow ray in `rays`.
fn light_area_sample(x: vec3<f32>, ns: vec3<f32>, ng: vec3<f32>, u: vec4<f32>, rays: ptr<function, u32>) -> LightSample {
    var out = LightSample(vec3<f32>(0.0), 0.0, vec3<f32>(0.0, 0.0, 1.0), false);
    let li = pick_light(u.xy);
    let light = light_at(li);
    let y = warp_uniform_triangle(u.zw, light.corner, light.edge_a, light.edge_b);
    let st = light_shade(li);
    let d = y - x;
    let dist2 = dot(d, d);
    if !(dist2 > 0.0) {
        return out;
    }
    let dist = sqrt(dist2);
    let wi = d / dist;
    let cos_x = dot(ns, wi);
    let mat = material_at(st.material);
    var cos_l = -dot(st.ng, wi);
    if mat.emission.w > 0.0 {
        cos_l = abs(cos_l);
    }
    if cos_x <= 0.0 || cos_l <= 0.0 {
        return out;
    }
    out.pdf = light_pdf(st, dist, cos_l);
    out.wi = wi;
    out.value = mat.emission.xyz * (cos_x / out.pdf);
    if dot(ng, wi) > 0.0 {
        // The shadow ray ends just before the light: its end is pulled back toward x.
        let y_off = offset_ray(y, select(-st.ng, st.ng, dot(st.ng, wi) < 0.0));
        *rays += 1u;
        out.visible = !trace_any(x, y_off - x, 1.0);
    }
    return out;
}

// ---------------------------------------------------------------------------------------------
// Multiple importance sampling: one light-area sample and one BSDF sample, each weighted
// against the other strategy's pdf for the same direction, by the balance heuristic or by the
// power heuristic (β = 2).
// ---------------------------------------------------------------------------------------------

fn mis_weight(a: f32, b: f32, balance: bool) -> f32 {
    if balance {
        return balance_heuristic(a, b);
    }
    return power_heuristic(a, b);
}

fn mis_incident(x: vec3<f32>, ns: vec3<f32>, ng: vec3<f32>, f: vec3<f32>, s: ptr<function, Sampler>, rays: ptr<function, u32>, balance: bool) -> vec3<f32> {
    let u = vec4<f32>(sampler_next_2d(s), sampler_next_2d(s));
    var e = vec3<f32>(0.0);
    let l = light_area_sample(x, ns, ng, u, rays);
    if l.visible {
        e += l.value * mis_weight(l.pdf, bsdf_pdf(ns, l.wi), balance);
    }
    let b = bsdf_sample(ns, sampler_next_2d(s));
    let cos_i = dot(b.wi, ns);
    if cos_i > 0.0 && dot(b.wi, ng) > 0.0 && b.pdf > 0.0 {
        let a = arrival(x, b.wi, rays);
        var w = 1.0;
        if a.pdf_light > 0.0 {
            w = mis_weight(b.pdf, a.pdf_light, balance);
        }
        e += a.le * (cos_i * w / b.pdf);
    }
    return f * e;
}

// ---------------------------------------------------------------------------------------------
// The scene's one rectangular light (params.rect_*): a point at (u, v) of its parametrisation,
// for the light-rect and light-centre strategies
// ---------------------------------------------------------------------------------------------

// L_e V cos θ_x cos θ_y A / d² for the light point corner + u·edge_u + v·edge_v: with (u, v)
// uniform in the square an unbiased estimate (pdf 1 / A); at (½, ½) the point-light
// approximation of the whole light at its centre. Counts its shadow ray in `rays`.
fn rect_light_point(x: vec3<f32>, ns: vec3<f32>, ng: vec3<f32>, uv: vec2<f32>, rays: ptr<function, u32>) -> vec3<f32> {
    let y = params.rect_corner + uv.x * params.rect_edge_u + uv.y * params.rect_edge_v;
    let n = params.rect_normal;
    let d = y - x;
    let dist2 = dot(d, d);
    if !(dist2 > 0.0) {
        return vec3<f32>(0.0);
    }
    let wi = d * inverseSqrt(dist2);
    let cos_x = dot(ns, wi);
    var cos_l = -dot(n, wi);
    if params.rect_two_sided != 0u {
        cos_l = abs(cos_l);
    }
    if cos_x <= 0.0 || dot(ng, wi) <= 0.0 || cos_l <= 0.0 {
        return vec3<f32>(0.0);
    }
    // The shadow ray ends just before the light: its end is pulled back toward x.
    let y_off = offset_ray(y, select(-n, n, dot(n, wi) < 0.0));
    *rays += 1u;
    if trace_any(x, y_off - x, 1.0) {
        return vec3<f32>(0.0);
    }
    return params.rect_emission * (cos_x * cos_l * params.rect_area / dist2);
}
