// ---------------------------------------------------------------------------------------------
// Estimators of the light arriving at a surface point straight from the emitters,
// ∫ f L_e(y → x) V cos θ dω for a constant (Lambertian) f: f = albedo / π gives reflected direct
// light, f = 1 the irradiance. The strategy is the constant STRATEGY, set by the kernel's
// composition (render::kernel::kernel_source) to the index of integrator::Strategy::ALL, so the
// compiler drops every other branch.
// ---------------------------------------------------------------------------------------------

const S_UNIFORM: u32 = 0u;
const S_COSINE: u32 = 1u;
const S_BSDF: u32 = 2u;
const S_LIGHT_AREA: u32 = 3u;
const S_LIGHT_SOLID_ANGLE: u32 = 4u;
const S_MIS_BALANCE: u32 = 5u;
const S_MIS_POWER: u32 = 6u;
const S_CV: u32 = 7u;
const S_LIGHT_RECT: u32 = 8u;
const S_LIGHT_CENTRE: u32 = 9u;

// Balance heuristic weight of a strategy with pdf `a` against one with pdf `b`.
fn balance_heuristic(a: f32, b: f32) -> f32 {
    return select(0.0, a / (a + b), a > 0.0);
}

fn mis_weight(a: f32, b: f32) -> f32 {
    if STRATEGY == S_MIS_BALANCE {
        return balance_heuristic(a, b);
    }
    return power_heuristic(a, b);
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
    let st = shade_tris[hit.tri];
    let mat = materials[st.material];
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

fn pick_light(u: vec2<f32>) -> u32 {
    let n = params.light_count;
    var li = min(u32(u.x * f32(n)), n - 1u);
    if u.y >= lights[li].threshold {
        li = lights[li].alias_index;
    }
    return li;
}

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
    let light = lights[pick_light(u.xy)];
    let y = warp_uniform_triangle(u.zw, light.p0, light.e1, light.e2);
    let st = shade_tris[light.tri];
    let d = y - x;
    let dist2 = dot(d, d);
    if !(dist2 > 0.0) {
        return out;
    }
    let dist = sqrt(dist2);
    let wi = d / dist;
    let cos_x = dot(ns, wi);
    let mat = materials[st.material];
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

// A direction uniform by the solid angle of a light triangle chosen by power (Arvo's spherical
// triangle sampling): estimate L_e V cos θ_x Ω / pmf.
fn light_solid_angle(x: vec3<f32>, ns: vec3<f32>, ng: vec3<f32>, u: vec4<f32>, rays: ptr<function, u32>) -> vec3<f32> {
    let light = lights[pick_light(u.xy)];
    let st = shade_tris[light.tri];
    let mat = materials[st.material];
    let a = normalize(light.p0 - x);
    let b = normalize(light.p0 + light.e1 - x);
    let c = normalize(light.p0 + light.e2 - x);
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
    let t = dot(light.p0 - x, st.ng) / dot(wi, st.ng);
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

// ---------------------------------------------------------------------------------------------
// The scene's one rectangular light (params.rect_*): a point at (u, v) of its parametrisation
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

// ---------------------------------------------------------------------------------------------
// Control variate: Lambert's formula for the unoccluded irradiance of a triangle
// ---------------------------------------------------------------------------------------------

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
        let light = lights[i];
        let st = shade_tris[light.tri];
        let mat = materials[st.material];
        if dot(x - light.p0, st.ng) > 0.0 || mat.emission.w > 0.0 {
            let p1 = light.p0 + light.e1;
            let p2 = light.p0 + light.e2;
            e += mat.emission.xyz * lambert_triangle(x, ns, light.p0, p1, p2);
        }
    }
    return e;
}

// ---------------------------------------------------------------------------------------------
// The strategies
// ---------------------------------------------------------------------------------------------

// One-sample estimate of ∫ f L_e V cos θ dω at x (offset), with shading normal `ns` and
// geometric normal `ng` on the side the camera ray arrived from.
fn incident(x: vec3<f32>, ns: vec3<f32>, ng: vec3<f32>, f: vec3<f32>, s: ptr<function, Sampler>, rays: ptr<function, u32>) -> vec3<f32> {
    if STRATEGY == S_UNIFORM {
        let wi = onb(ns) * warp_uniform_hemisphere(sampler_next_2d(s));
        return f * directional(x, ns, ng, wi, 0.5 * INV_PI, rays);
    }
    if STRATEGY == S_COSINE {
        let wi = onb(ns) * warp_cosine_hemisphere(sampler_next_2d(s));
        return f * directional(x, ns, ng, wi, max(dot(wi, ns), 0.0) * INV_PI, rays);
    }
    if STRATEGY == S_BSDF {
        let b = bsdf_sample(ns, sampler_next_2d(s));
        return f * directional(x, ns, ng, b.wi, b.pdf, rays);
    }
    if STRATEGY == S_LIGHT_RECT {
        return f * rect_light_point(x, ns, ng, sampler_next_2d(s), rays);
    }
    if STRATEGY == S_LIGHT_CENTRE {
        return f * rect_light_point(x, ns, ng, vec2<f32>(0.5), rays);
    }
    let u = vec4<f32>(sampler_next_2d(s), sampler_next_2d(s));
    if STRATEGY == S_LIGHT_AREA {
        let l = light_area_sample(x, ns, ng, u, rays);
        return f * select(vec3<f32>(0.0), l.value, l.visible);
    }
    if STRATEGY == S_LIGHT_SOLID_ANGLE {
        return f * light_solid_angle(x, ns, ng, u, rays);
    }
    if STRATEGY == S_CV {
        // E = E_unoccluded + (E_visible − E_unoccluded): the estimate of the difference is
        // −L_e cos/pdf for a blocked light point and 0 for a visible one.
        let l = light_area_sample(x, ns, ng, u, rays);
        return f * (unoccluded_irradiance(x, ns) - select(l.value, vec3<f32>(0.0), l.visible));
    }
    // Multiple importance sampling: one light-area sample and one BSDF sample, each weighted
    // against the other strategy's pdf for the same direction.
    var e = vec3<f32>(0.0);
    let l = light_area_sample(x, ns, ng, u, rays);
    if l.visible {
        e += l.value * mis_weight(l.pdf, bsdf_pdf(ns, l.wi));
    }
    let b = bsdf_sample(ns, sampler_next_2d(s));
    let cos_i = dot(b.wi, ns);
    if cos_i > 0.0 && dot(b.wi, ng) > 0.0 && b.pdf > 0.0 {
        let a = arrival(x, b.wi, rays);
        var w = 1.0;
        if a.pdf_light > 0.0 {
            w = mis_weight(b.pdf, a.pdf_light);
        }
        e += a.le * (cos_i * w / b.pdf);
    }
    return f * e;
}
