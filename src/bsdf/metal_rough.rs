//! The glTF 2.0 metallic-roughness BRDF (glTF 2.0 specification, Appendix B "BRDF
//! Implementation"), the Rust twin of `shaders/bsdf/metal_rough.wgsl` (interface
//! `pathlab::bsdf`): the same formulas in the same order in f32.
//!
//! # The BRDF
//! In the local frame (N = +Z), V = wo, L = wi, H = normalize(V + L), α = roughness²
//! (floored at [`ALPHA_MIN`]):
//!
//! ```text
//! material       = mix(dielectric_brdf, metal_brdf, metallic)
//! dielectric_brdf = fresnel_mix(ior 1.5, base = base_color / π, layer = specular_brdf(α))
//!                 = mix(base_color / π, specular_brdf, Fd),   Fd = 0.04 + 0.96 (1 − |V·H|)⁵
//! metal_brdf      = conductor_fresnel(f0 = base_color, specular_brdf(α))
//!                 = specular_brdf · (base_color + (1 − base_color)(1 − |V·H|)⁵)
//! specular_brdf   = V_GGX · D_GGX
//! D_GGX           = α² / (π ((N·H)² (α² − 1) + 1)²)
//! V_GGX           = G2 / (4 |N·L| |N·V|)        (height-correlated Smith, Heitz 2014)
//!                 = 0.5 / (N·L √((N·V)²(1 − α²) + α²) + N·V √((N·L)²(1 − α²) + α²))
//! ```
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
//! The lobe probability estimates each lobe's albedo from the Fresnel factor at the viewing
//! angle, w = (1 − N·V)⁵: specular s = (1 − metallic)(0.04 + 0.96 w) + metallic·mean(base_color +
//! (1 − base_color) w), diffuse d = (1 − metallic)(1 − 0.04 − 0.96 w)·mean(base_color), and
//! p_s = clamp(s / (s + d), 0.1, 1) (1 where s + d = 0). The floor 0.1 keeps the specular peak
//! sampled on bright diffuse surfaces; p_s reaches 1 only where d = 0, i.e. where there is no
//! diffuse reflection, so the diffuse lobe is never left unsampled where it is not zero.
//!
//! Where the specular lobe drew L, `bsdf_sample` evaluates D at the sampled H rather than at
//! normalize(V + L) (the same direction up to rounding): at small α, H recomputed from an f32 L
//! carries a relative error of ~10⁻⁴ in D; with the sampled H, D cancels between f and the pdf.
//!
//! # What it loses, and where it gains
//! Single scattering only (no energy compensation): the microfacet model drops the light that
//! scatters more than once between microfacets, which grows with roughness. Measured by
//! [`super::BsdfKind::albedo`] (quadrature error < 2·10⁻⁴; tests/bsdf.rs prints the tables), a
//! white metal (base_color 1, metallic 1) reflects, at N·V = 1 / 0.5 / 0.1:
//! 1.000 / 1.000 / 1.000 at roughness 0.05, 0.916 / 0.857 / 0.892 at roughness 0.5 and
//! 0.307 / 0.451 / 0.760 at roughness 1 (at α = 1 and N·V = 1 the closed form is 1 − ln 2 ≈ 0.307).
//!
//! The spec's `fresnel_mix` is not energy conserving either way: the diffuse base is weighted by
//! 1 − F(V·H) per direction, while the specular layer near the mirror direction takes F at the
//! small V·H of a grazing view, so a white dielectric reflects more than it receives at grazing
//! angles: 0.997 / 1.011 / 1.110 at roughness 0.5 and 1.000 / 1.025 / 1.547 at roughness 0
//! (N·V = 1 / 0.5 / 0.1), up to 1.80 at N·V = 0.03. This is the formula of Appendix B, kept as
//! written; an albedo-scaling layering would bound it but is not part of the spec.
//!
//! # References
//! - The Khronos Group, glTF 2.0 Specification, Appendix B: BRDF Implementation.
//! - E. Heitz, "Understanding the Masking-Shadowing Function in Microfacet-Based BRDFs", JCGT
//!   3(2), 2014 (height-correlated Smith G2).
//! - E. Heitz, "Sampling the GGX Distribution of Visible Normals", JCGT 7(4), 2018.
//! - J. Dupuy, A. Benyoub, "Sampling Visible GGX Normals with Spherical Caps", HPG 2023.

use super::{BsdfInfo, BsdfParams, BsdfSample};
use crate::warp::cosine_hemisphere;
use glam::Vec3;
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
    let base = m.base();
    let w = schlick_weight(nv);
    let fd = F0_DIELECTRIC + (1.0 - F0_DIELECTRIC) * w;
    let fm = base + (Vec3::ONE - base) * w;
    let s = (1.0 - m.metallic) * fd + m.metallic * ((fm.x + fm.y + fm.z) / 3.0);
    let d = (1.0 - m.metallic) * (1.0 - fd) * ((base.x + base.y + base.z) / 3.0);
    if s + d > 0.0 {
        (s / (s + d)).clamp(MIN_SPECULAR_PROBABILITY, 1.0)
    } else {
        1.0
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
    let dielectric = base * (INV_PI * (1.0 - fd)) + Vec3::splat(spec * fd);
    let metal = (base + (Vec3::ONE - base) * w) * spec;
    let f = dielectric * (1.0 - m.metallic) + metal * m.metallic;
    let ps = specular_probability(m, nv);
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
