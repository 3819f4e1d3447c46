// ---------------------------------------------------------------------------------------------
// The glTF 2.0 metallic-roughness BRDF (glTF 2.0 spec, Appendix B) made energy conserving,
// interface pathlab::bsdf (see src/bsdf/mod.rs), twin of src/bsdf/metal_rough.rs (same formulas,
// same order, f32; the formulas, what pathlab does beyond the spec and why, the lobe choice and
// the references are in that file's header). Local shading frame, normal +Z, V = wo, L = wi,
// H = normalize(V + L), α = max(roughness², 1e-3), μo = N·V, μi = N·L:
//   f = mix(Fd·D·Vis + base_color/π·(1 − E_s(μo))(1 − E_s(μi))/(1 − Ē_s),
//           D·Vis·(base_color + (1 − base_color)(1 − |V·H|)⁵)
//             + F_ms·(1 − E(μo))(1 − E(μi))/(π(1 − Ē)),   metallic),
//   Fd = 0.04 + 0.96 (1 − |V·H|)⁵, F_ms = F_avg² Ē/(1 − F_avg(1 − Ē)),
//   F_avg = base_color + (1 − base_color)/21,
//   D   = 1 / (π α² ((Hx² + Hy²)/α² + Hz²)²)            (GGX / Trowbridge–Reitz),
//   Vis = 0.5 / (N·L √((N·V)²(1−α²)+α²) + N·V √((N·L)²(1−α²)+α²))   (height-correlated Smith).
// The spec's fresnel_mix is replaced by albedo-scaled layering (it reflected up to 1.8× what
// it received at grazing angles) and the metal gets Kulla–Conty multiple scattering; E, E_s and
// their averages are looked up in pathlab::bsdf::albedo_table (a storage buffer at group 0,
// binding 15, that a kernel using this BSDF must bind: AlbedoTable::buffer_data).
// Sampling: u.x picks the specular lobe with probability p_s (visible normals by the spherical
// cap of Dupuy & Benyoub 2023, reflected; density D/(2(N·V + √(…)))) or the diffuse lobe
// (cosine, for the base and the multiple-scattering lobe); pdf = p_s·pdf_spec +
// (1 − p_s)·pdf_diffuse; reflections below the horizon are no sample.
// ---------------------------------------------------------------------------------------------
#define_import_path pathlab::bsdf

#import pathlab::render::common::{PI, INV_PI}
#import pathlab::warp::warp_cosine_hemisphere
#import pathlab::bsdf::albedo_table::{albedo_complement, albedo_average_complement}

// A surface's parameters (32 bytes in storage: base_color at 0, metallic at 12, roughness at
// 16). base_color: linear RGB, the diffuse albedo of the dielectric and F0 of the metal;
// metallic: the mix of the two in [0, 1]; roughness: glTF perceptual roughness, α = roughness².
struct BsdfParams {
    base_color: vec3<f32>,
    metallic: f32,
    roughness: f32,
}

// Lobes bsdf_sample chooses between by u.x (the specular and the diffuse one).
const BSDF_LOBES: u32 = 2u;

// A sampled direction: weight = f·cos θi / pdf; pdf = 0 means no sample.
struct BsdfSample {
    wi: vec3<f32>,
    weight: vec3<f32>,
    pdf: f32,
}

// F0 of the dielectric (ior 1.5), the floor of α, the floor of the specular lobe's probability.
const F0_DIELECTRIC: f32 = 0.04;
const ALPHA_MIN: f32 = 1e-3;
const MIN_SPECULAR_PROBABILITY: f32 = 0.1;

fn bsdf_alpha(m: BsdfParams) -> f32 {
    return max(m.roughness * m.roughness, ALPHA_MIN);
}

// Schlick's Fresnel weight (1 − c)⁵.
fn schlick_weight(c: f32) -> f32 {
    let t = clamp(1.0 - c, 0.0, 1.0);
    let t_sq = t * t;
    return t_sq * t_sq * t;
}

fn ggx_d(alpha: f32, h: vec3<f32>) -> f32 {
    let a_sq = alpha * alpha;
    let t = (h.x * h.x + h.y * h.y) / a_sq + h.z * h.z;
    return 1.0 / (PI * a_sq * t * t);
}

// √(c²(1 − α²) + α²).
fn smith_root(alpha: f32, c: f32) -> f32 {
    let a_sq = alpha * alpha;
    return sqrt(c * c * (1.0 - a_sq) + a_sq);
}

// Kulla–Conty's Fresnel factor of the multiply scattered energy, avg_c = 1 − Ē.
fn multiple_scattering_fresnel(f0: vec3<f32>, avg_c: f32) -> vec3<f32> {
    let f_avg = f0 + (vec3<f32>(1.0) - f0) * (1.0 / 21.0);
    return f_avg * f_avg * (1.0 - avg_c) / (vec3<f32>(1.0) - f_avg * avg_c);
}

// p_s from the complements c = (1 − E, 1 − E_s) at the viewing cosine and the averages'.
fn lobe_probability(m: BsdfParams, nv: f32, c: vec2<f32>, avg_c: vec2<f32>) -> f32 {
    let base = m.base_color;
    let w = schlick_weight(nv);
    let fm = base + (vec3<f32>(1.0) - base) * w;
    let fms = multiple_scattering_fresnel(base, avg_c.x);
    let s = (1.0 - m.metallic) * (1.0 - c.y) + m.metallic * (1.0 - c.x) * ((fm.x + fm.y + fm.z) / 3.0);
    let d = (1.0 - m.metallic) * c.y * ((base.x + base.y + base.z) / 3.0)
        + m.metallic * c.x * ((fms.x + fms.y + fms.z) / 3.0);
    if s + d > 0.0 {
        return clamp(s / (s + d), MIN_SPECULAR_PROBABILITY, 1.0);
    }
    return 1.0;
}

fn specular_probability(m: BsdfParams, nv: f32) -> f32 {
    let a = bsdf_alpha(m);
    return lobe_probability(m, nv, albedo_complement(nv, a), albedo_average_complement(a));
}

// (1 − E(μo))(1 − E(μi)) / (1 − Ē), 0 where 1 − Ē is 0.
fn escaped(co: f32, ci: f32, avg_c: f32) -> f32 {
    if avg_c > 0.0 {
        return co * ci / avg_c;
    }
    return 0.0;
}

// f·cos θi (xyz) and the mixture pdf (w) at (wo, wi) with half vector h.
fn bsdf_terms(m: BsdfParams, wo: vec3<f32>, wi: vec3<f32>, h: vec3<f32>) -> vec4<f32> {
    if wo.z <= 0.0 || wi.z <= 0.0 {
        return vec4<f32>(0.0);
    }
    let base = m.base_color;
    let a = bsdf_alpha(m);
    let nv = wo.z;
    let nl = wi.z;
    let w = schlick_weight(abs(dot(wo, h)));
    let d = ggx_d(a, h);
    let root_v = smith_root(a, nv);
    let root_l = smith_root(a, nl);
    let spec = d * (0.5 / (nl * root_v + nv * root_l));
    let fd = F0_DIELECTRIC + (1.0 - F0_DIELECTRIC) * w;
    let co = albedo_complement(nv, a);
    let ci = albedo_complement(nl, a);
    let avg_c = albedo_average_complement(a);
    let dielectric = base * (INV_PI * escaped(co.y, ci.y, avg_c.y)) + vec3<f32>(spec * fd);
    let metal = (base + (vec3<f32>(1.0) - base) * w) * spec
        + multiple_scattering_fresnel(base, avg_c.x) * (INV_PI * escaped(co.x, ci.x, avg_c.x));
    let f = dielectric * (1.0 - m.metallic) + metal * m.metallic;
    let ps = lobe_probability(m, nv, co, avg_c);
    let pdf_spec = d * 0.5 / (nv + root_v);
    let pdf_diffuse = nl * INV_PI;
    return vec4<f32>(f * nl, ps * pdf_spec + (1.0 - ps) * pdf_diffuse);
}

fn bsdf_half(wo: vec3<f32>, wi: vec3<f32>) -> vec3<f32> {
    let h = wo + wi;
    return h / length(h);
}

// f(wo, wi)·cos θi.
fn bsdf_eval(m: BsdfParams, wo: vec3<f32>, wi: vec3<f32>) -> vec3<f32> {
    if wo.z <= 0.0 || wi.z <= 0.0 {
        return vec3<f32>(0.0);
    }
    return bsdf_terms(m, wo, wi, bsdf_half(wo, wi)).xyz;
}

// The solid-angle (mixture) density of bsdf_sample.
fn bsdf_pdf(m: BsdfParams, wo: vec3<f32>, wi: vec3<f32>) -> f32 {
    if wo.z <= 0.0 || wi.z <= 0.0 {
        return 0.0;
    }
    return bsdf_terms(m, wo, wi, bsdf_half(wo, wi)).w;
}

// A visible GGX normal seen from wo (Dupuy & Benyoub 2023, spherical cap); w = 0 in the
// measure-zero case where the stretched half vector vanishes.
fn sample_vndf(alpha: f32, wo: vec3<f32>, u: vec2<f32>) -> vec4<f32> {
    let wsu = vec3<f32>(alpha * wo.x, alpha * wo.y, wo.z);
    let ws = wsu / length(wsu);
    let phi = 2.0 * PI * u.x;
    let z = (1.0 - u.y) * (1.0 + ws.z) - ws.z;
    let sin_t = sqrt(clamp(1.0 - z * z, 0.0, 1.0));
    let c = vec3<f32>(sin_t * cos(phi), sin_t * sin(phi), z);
    let hs = c + ws;
    let hh = vec3<f32>(alpha * hs.x, alpha * hs.y, hs.z);
    let l = length(hh);
    if l > 0.0 {
        return vec4<f32>(hh / l, 1.0);
    }
    return vec4<f32>(0.0);
}

fn bsdf_sample(m: BsdfParams, wo: vec3<f32>, u: vec3<f32>) -> BsdfSample {
    var none: BsdfSample;
    if wo.z <= 0.0 {
        return none;
    }
    let a = bsdf_alpha(m);
    let ps = specular_probability(m, wo.z);
    var wi: vec3<f32>;
    var h: vec3<f32>;
    if u.x < ps {
        let hv = sample_vndf(a, wo, u.yz);
        if hv.w == 0.0 {
            return none;
        }
        h = hv.xyz;
        wi = h * (2.0 * dot(wo, h)) - wo;
    } else {
        wi = warp_cosine_hemisphere(u.yz);
        h = bsdf_half(wo, wi);
    }
    if wi.z <= 0.0 {
        return none;
    }
    let t = bsdf_terms(m, wo, wi, h);
    if !(t.w > 0.0) {
        return none;
    }
    return BsdfSample(wi, t.xyz / t.w, t.w);
}
