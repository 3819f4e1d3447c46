//! The glTF 2.0 metallic-roughness BRDF (glTF 2.0 specification, Appendix B "BRDF
//! Implementation"), the Rust twin of `shaders/bsdf/metal_rough.wgsl` (interface
//! `pathlab::bsdf`): the same formulas in the same order in f32.
//!
//! # The BRDF
//! In the local frame (N = +Z), V = wo, L = wi, H = normalize(V + L), α = roughness²
//! (floored at [`ALPHA_MIN`]), μo = N·V, μi = N·L:
//!
//! ```text
//! material        = mix(dielectric_brdf, metal_brdf, metallic)                  (spec)
//! dielectric_brdf = Fd · specular_brdf                                           (spec)
//!                 + base_color/π · (1 − E_s(μo)) (1 − E_s(μi)) / (1 − Ē_s)       (pathlab)
//!                   Fd = 0.04 + 0.96 (1 − |V·H|)⁵
//! metal_brdf      = specular_brdf · (base_color + (1 − base_color)(1 − |V·H|)⁵)  (spec)
//!                 + F_ms · (1 − E(μo)) (1 − E(μi)) / (π (1 − Ē))                 (pathlab)
//!                   F_ms = F_avg² Ē / (1 − F_avg (1 − Ē)), F_avg = base_color + (1 − base_color)/21
//! specular_brdf   = V_GGX · D_GGX                                                (spec)
//! D_GGX           = α² / (π ((N·H)² (α² − 1) + 1)²)
//! V_GGX           = G2 / (4 |N·L| |N·V|)        (height-correlated Smith, Heitz 2014)
//!                 = 0.5 / (N·L √((N·V)²(1 − α²) + α²) + N·V √((N·L)²(1 − α²) + α²))
//! ```
//!
//! E(μ, α) is the directional albedo of specular_brdf alone (a white metal's single
//! scattering), E_s(μ, α) that of Fd·specular_brdf (the dielectric's specular layer), Ē and Ē_s
//! their cosine-weighted averages 2∫E μ dμ; all four come from [`super::albedo_table`]
//! (precomputed by f64 quadrature, bilinear lookup in f32, the same in both twins).
//!
//! # What pathlab does beyond the spec, and why
//! The spec's terms marked (spec) are kept exactly. Two things differ:
//!
//! 1. **The dielectric's base is layered by albedo scaling** (Kelemen & Szirmay-Kalos 2001;
//!    the layering of Enterprise PBR, OpenPBR, Kulla & Conty 2017) in place of the spec's
//!    `fresnel_mix`, which weights the base by 1 − F(V·H) per direction pair. That weighting is
//!    not energy conserving: near the mirror direction of a grazing view the specular layer
//!    takes F at the small V·H while the base, spread over all L, keeps 1 − F at the larger
//!    V·H of most pairs, so a white dielectric reflected more than it received: 1.025 at μ 0.5
//!    and 1.547 at μ 0.1 (roughness 0), up to 1.80 at μ 0.03, half-metals 1.40. With albedo
//!    scaling the base gets exactly what the layer does not reflect: a white dielectric's
//!    albedo is E_s(μo) + (1 − E_s(μo))·2∫(1 − E_s(μi)) μi dμi / (1 − Ē_s) = 1, for any
//!    base_color it is E_s(μo) + base_color (1 − E_s(μo)) ≤ 1, and the term is symmetric in
//!    (μo, μi), hence reciprocal. The specular layer is the spec's.
//! 2. **The metal gets Kulla & Conty's (2017) multiple-scattering lobe**: single-scattering
//!    microfacet models lose the light that bounces between microfacets (a white metal
//!    reflected only 0.307 at roughness 1, μ 1). The lobe returns it with the reciprocal shape
//!    (1 − E(μo))(1 − E(μi))/(π(1 − Ē)), whose albedo is 1 − E(μo), times F_ms, the Fresnel
//!    of the average multiply scattered path; F_ms = 1 for base_color 1, F_ms ≤ F_avg ≤ 1 in
//!    general, so the metal's albedo is at most E(μo) + (1 − E(μo)) = 1. The dielectric's
//!    specular layer gets no such lobe: what its single scattering loses goes into the base
//!    by the layering above (so only its colour, base_color in place of white, differs).
//!
//! Both identities hold for the tabulated E exactly (the averages are the exact integrals of
//! the interpolated table, see [`super::albedo_table`]); what remains is the difference between
//! the true single-scattering albedo and the table's, E(μo) − E_tab(μo). The table is a lower
//! envelope of 1 − E, so that difference is ≤ 0 (albedo ≤ 1) up to the quadrature's noise, and
//! it is the only energy lost. Measured (tests/bsdf.rs `directional_albedo_bounds`, μ from 1
//! to 0.01, roughness 0 to 1, metallic 0 / 0.5 / 1, base_color 1): every albedo within
//! [0.9867, 1.0001] (the quadrature's tolerance is 2·10⁻⁴; the least is the white dielectric
//! at roughness 0, μ 0.01); white metal at μ 1 / 0.5 / 0.1: 1.0000 / 1.0000 / 0.9997 at
//! roughness 0.05, 0.9995 / 0.9998 / 0.9998 at roughness 0.5, 1.0000 / 1.0000 / 1.0000 at
//! roughness 1; white dielectric at roughness 0.5: 1.0000 / 0.9999 / 1.0000.
//!
//! F0 = ((1 − ior)/(1 + ior))² = 0.04 for ior 1.5. D is computed in the algebraically equal
//! form 1 / (π α² ((Hx² + Hy²)/α² + Hz²)²), which does not cancel (N·H)²(α² − 1) + 1 against
//! itself near H = N: in f32 that cancellation costs percents of D at α = 10⁻³.
//! `bsdf_eval` returns material·N·L (0 when N·L ≤ 0 or N·V ≤ 0).
//!
//! # Sampling
//! One sample, two lobes, chosen by `u.x`:
//! - specular with probability p_s: the visible normal H of the GGX distribution seen from V,
//!   by the spherical cap of Dupuy & Benyoub 2023 ("Sampling Visible GGX Normals with Spherical
//!   Caps", Listing 3, from `u.yz`), reflected: L = 2 (V·H) H − V. Its density is
//!   D_v(H) / (4 V·H) with D_v = G1(V) max(0, V·H) D(H) / N·V (Heitz 2018), which simplifies
//!   with G1(V) = 2 N·V / (N·V + √((N·V)²(1 − α²) + α²)) to D(H) / (2 (N·V + √(…))).
//!   A reflection below the horizon (N·L ≤ 0) is no sample (pdf 0): the densities of the drawn
//!   directions then integrate to 1 − p_s·P(N·L ≤ 0), which tests/bsdf.rs checks.
//! - diffuse with probability 1 − p_s: the cosine-weighted hemisphere from `u.yz`
//!   ([`crate::warp::cosine_hemisphere`]), density N·L / π.
//!
//! `bsdf_pdf` is the mixture p_s·pdf_spec + (1 − p_s)·pdf_diffuse (one-sample MIS over the lobes,
//! balance heuristic), and the weight is material·N·L / pdf_mixture whichever lobe drew L.
//!
//! The lobe probability estimates each lobe's albedo at the viewing angle from the table
//! (c = 1 − E(μo), c_s = 1 − E_s(μo)) and the Fresnel weight w = (1 − N·V)⁵: specular
//! s = (1 − metallic)(1 − c_s) + metallic (1 − c)·mean(base_color + (1 − base_color) w), diffuse
//! (the base and the metal's multiple-scattering lobe, both cosine-like and sampled by the
//! cosine lobe) d = (1 − metallic) c_s·mean(base_color) + metallic c·mean(F_ms), and
//! p_s = clamp(s / (s + d), 0.1, 1) (1 where s + d = 0). The floor 0.1 keeps the specular peak
//! sampled on bright diffuse surfaces; p_s reaches 1 only where d = 0, i.e. where both
//! cosine-like terms vanish at this μo, so they are never left unsampled where they are not
//! zero.
//!
//! Where the specular lobe drew L, `bsdf_sample` evaluates D at the sampled H rather than at
//! normalize(V + L) (the same direction up to rounding): at small α, H recomputed from an f32 L
//! carries a relative error of ~10⁻⁴ in D; with the sampled H, D cancels between f and the pdf.
//!
//! # References
//! - The Khronos Group, glTF 2.0 Specification, Appendix B: BRDF Implementation.
//! - E. Heitz, "Understanding the Masking-Shadowing Function in Microfacet-Based BRDFs", JCGT
//!   3(2), 2014 (height-correlated Smith G2).
//! - E. Heitz, "Sampling the GGX Distribution of Visible Normals", JCGT 7(4), 2018.
//! - J. Dupuy, A. Benyoub, "Sampling Visible GGX Normals with Spherical Caps", HPG 2023.
//! - C. Kelemen, L. Szirmay-Kalos, "A Microfacet Based Coupled Specular-Matte BRDF Model with
//!   Importance Sampling", Eurographics 2001 (albedo-scaled layering).
//! - C. Kulla, A. Conty, "Revisiting Physically Based Shading at Imageworks", SIGGRAPH 2017
//!   course notes (multiple-scattering compensation, F_ms).

use super::albedo_table::TABLE;
use super::{BsdfInfo, BsdfParams, BsdfSample};
use crate::warp::cosine_hemisphere;
use glam::{Vec2, Vec3};
use std::f32::consts::{FRAC_1_PI as INV_PI, PI};

/// F0 of the dielectric: ((1 − ior)/(1 + ior))² for ior 1.5.
pub const F0_DIELECTRIC: f32 = 0.04;

/// The least microfacet α (roughness² below it is raised to it, so roughness 0 is α = 10⁻³):
/// D's peak 1/(πα²) ≈ 3·10⁵ and the sampled half vectors stay well inside f32's range and
/// precision, while the lobe (width ~α) is narrower than any pixel's footprint.
pub const ALPHA_MIN: f32 = 1e-3;

/// The floor of the specular lobe's probability where there is a diffuse lobe.
pub const MIN_SPECULAR_PROBABILITY: f32 = 0.1;

/// The microfacet α: roughness², at least [`ALPHA_MIN`].
pub fn alpha(m: &BsdfParams) -> f32 {
    (m.roughness * m.roughness).max(ALPHA_MIN)
}

/// Schlick's Fresnel weight (1 − c)⁵, c clamped to [0, 1].
pub fn schlick_weight(c: f32) -> f32 {
    let t = (1.0 - c).clamp(0.0, 1.0);
    let t_sq = t * t;
    t_sq * t_sq * t
}

/// GGX normal distribution D(h) for unit h: 1 / (π α² ((hx² + hy²)/α² + hz²)²).
pub fn ggx_d(alpha: f32, h: Vec3) -> f32 {
    let a_sq = alpha * alpha;
    let t = (h.x * h.x + h.y * h.y) / a_sq + h.z * h.z;
    1.0 / (PI * a_sq * t * t)
}

/// √(c²(1 − α²) + α²): the Smith term of direction cosine c (2Λ + 1 = this / c).
pub fn smith_root(alpha: f32, c: f32) -> f32 {
    let a_sq = alpha * alpha;
    (c * c * (1.0 - a_sq) + a_sq).sqrt()
}

/// The probability p_s of the specular lobe at viewing cosine `nv` (see the module header).
pub fn specular_probability(m: &BsdfParams, nv: f32) -> f32 {
    lobe_probability(
        m,
        nv,
        TABLE.complement(nv, alpha(m)),
        TABLE.average_complement(alpha(m)),
    )
}

/// Kulla and Conty's Fresnel factor of the multiply scattered energy, per channel:
/// F_ms = F_avg² Ē / (1 − F_avg (1 − Ē)), F_avg = f0 + (1 − f0)/21 (Schlick's cosine-weighted
/// average), from `avg_c` = 1 − Ē.
pub fn multiple_scattering_fresnel(f0: Vec3, avg_c: f32) -> Vec3 {
    let f_avg = f0 + (Vec3::ONE - f0) * (1.0 / 21.0);
    f_avg * f_avg * (1.0 - avg_c) / (Vec3::ONE - f_avg * avg_c)
}

/// p_s from the table's complements at the viewing cosine (`c` = (1 − E, 1 − E_s)) and the
/// averages' (`avg_c`).
pub fn lobe_probability(m: &BsdfParams, nv: f32, c: Vec2, avg_c: Vec2) -> f32 {
    let base = m.base();
    let w = schlick_weight(nv);
    let fm = base + (Vec3::ONE - base) * w;
    let fms = multiple_scattering_fresnel(base, avg_c.x);
    let s =
        (1.0 - m.metallic) * (1.0 - c.y) + m.metallic * (1.0 - c.x) * ((fm.x + fm.y + fm.z) / 3.0);
    let d = (1.0 - m.metallic) * c.y * ((base.x + base.y + base.z) / 3.0)
        + m.metallic * c.x * ((fms.x + fms.y + fms.z) / 3.0);
    if s + d > 0.0 {
        (s / (s + d)).clamp(MIN_SPECULAR_PROBABILITY, 1.0)
    } else {
        1.0
    }
}

/// (1 − E(μo))(1 − E(μi)) / (1 − Ē) per layer: the reciprocal shape of the energy the specular
/// layer does not reflect, 0 where 1 − Ē is 0.
fn escaped(co: f32, ci: f32, avg_c: f32) -> f32 {
    if avg_c > 0.0 {
        co * ci / avg_c
    } else {
        0.0
    }
}

/// f·cos θi and the mixture pdf at (wo, wi) with half vector `h` (the one shared computation of
/// eval, pdf and sample). Both 0 below either horizon.
pub fn terms(m: &BsdfParams, wo: Vec3, wi: Vec3, h: Vec3) -> (Vec3, f32) {
    if wo.z <= 0.0 || wi.z <= 0.0 {
        return (Vec3::ZERO, 0.0);
    }
    let base = m.base();
    let a = alpha(m);
    let nv = wo.z;
    let nl = wi.z;
    let w = schlick_weight(wo.dot(h).abs());
    let d = ggx_d(a, h);
    let root_v = smith_root(a, nv);
    let root_l = smith_root(a, nl);
    let spec = d * (0.5 / (nl * root_v + nv * root_l));
    let fd = F0_DIELECTRIC + (1.0 - F0_DIELECTRIC) * w;
    let co = TABLE.complement(nv, a);
    let ci = TABLE.complement(nl, a);
    let avg_c = TABLE.average_complement(a);
    let dielectric = base * (INV_PI * escaped(co.y, ci.y, avg_c.y)) + Vec3::splat(spec * fd);
    let metal = (base + (Vec3::ONE - base) * w) * spec
        + multiple_scattering_fresnel(base, avg_c.x) * (INV_PI * escaped(co.x, ci.x, avg_c.x));
    let f = dielectric * (1.0 - m.metallic) + metal * m.metallic;
    let ps = lobe_probability(m, nv, co, avg_c);
    let pdf_spec = d * 0.5 / (nv + root_v);
    let pdf_diffuse = nl * INV_PI;
    (f * nl, ps * pdf_spec + (1.0 - ps) * pdf_diffuse)
}

/// The half vector of wo and wi.
fn half(wo: Vec3, wi: Vec3) -> Vec3 {
    let h = wo + wi;
    h / h.length()
}

/// `bsdf_eval`: f(wo, wi)·cos θi.
pub fn eval(m: &BsdfParams, wo: Vec3, wi: Vec3) -> Vec3 {
    if wo.z <= 0.0 || wi.z <= 0.0 {
        return Vec3::ZERO;
    }
    terms(m, wo, wi, half(wo, wi)).0
}

/// `bsdf_pdf`: the mixture density of [`sample`].
pub fn pdf(m: &BsdfParams, wo: Vec3, wi: Vec3) -> f32 {
    if wo.z <= 0.0 || wi.z <= 0.0 {
        return 0.0;
    }
    terms(m, wo, wi, half(wo, wi)).1
}

/// The density of the specular lobe alone at any wi, not clipped at the horizon: the VNDF
/// reflection density D_v(h) / (4 wo·h) with h = normalize(wo + wi), 0 where wo·h ≤ 0 or
/// h.z ≤ 0. Over the whole sphere it integrates to one; its mass below the horizon is what
/// [`sample`] drops.
pub fn vndf_reflection_pdf(m: &BsdfParams, wo: Vec3, wi: Vec3) -> f32 {
    let hh = wo + wi;
    let l = hh.length();
    if wo.z <= 0.0 || l <= 0.0 {
        return 0.0;
    }
    let h = hh / l;
    if h.z <= 0.0 || wo.dot(h) <= 0.0 {
        return 0.0;
    }
    let a = alpha(m);
    ggx_d(a, h) * 0.5 / (wo.z + smith_root(a, wo.z))
}

/// A visible normal of the GGX distribution seen from `wo` (Dupuy & Benyoub 2023, spherical
/// cap), from two uniforms; `None` in the measure-zero case where the stretched half vector
/// vanishes.
pub fn sample_vndf(alpha: f32, wo: Vec3, u: [f32; 2]) -> Option<Vec3> {
    let ws = Vec3::new(alpha * wo.x, alpha * wo.y, wo.z);
    let ws = ws / ws.length();
    let phi = 2.0 * PI * u[0];
    let z = (1.0 - u[1]) * (1.0 + ws.z) - ws.z;
    let sin_t = (1.0 - z * z).clamp(0.0, 1.0).sqrt();
    let c = Vec3::new(sin_t * phi.cos(), sin_t * phi.sin(), z);
    let hs = c + ws;
    let hh = Vec3::new(alpha * hs.x, alpha * hs.y, hs.z);
    let l = hh.length();
    if l > 0.0 {
        Some(hh / l)
    } else {
        None
    }
}

/// `bsdf_sample`: the lobe by `u[0]`, the direction by `u[1], u[2]`.
pub fn sample(m: &BsdfParams, wo: Vec3, u: [f32; 3]) -> BsdfSample {
    if wo.z <= 0.0 {
        return BsdfSample::NONE;
    }
    let a = alpha(m);
    let ps = specular_probability(m, wo.z);
    let (wi, h) = if u[0] < ps {
        let Some(h) = sample_vndf(a, wo, [u[1], u[2]]) else {
            return BsdfSample::NONE;
        };
        (h * (2.0 * wo.dot(h)) - wo, h)
    } else {
        let wi = cosine_hemisphere([u[1], u[2]]);
        (wi, half(wo, wi))
    };
    if wi.z <= 0.0 {
        return BsdfSample::NONE;
    }
    let (fcos, pdf) = terms(m, wo, wi, h);
    if pdf.is_nan() || pdf <= 0.0 {
        return BsdfSample::NONE;
    }
    BsdfSample {
        wi,
        weight: fcos / pdf,
        pdf,
    }
}

/// The metallic-roughness BRDF's descriptor (see [`super::BsdfInfo`]).
pub const BSDF: BsdfInfo = BsdfInfo {
    name: "metal_rough",
    help: "glTF 2.0 metallic-roughness: GGX specular with Schlick Fresnel over a Lambert base",
    wgsl: "bsdf/metal_rough.wgsl",
    eval,
    pdf,
    sample,
    alpha,
};
