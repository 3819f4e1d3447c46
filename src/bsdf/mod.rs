//! BSDFs: what a surface does with light. Each BSDF here has its WGSL twin under `shaders/bsdf/`
//! that computes the same formulas in the same order in f32; tests/bsdf.rs checks the two
//! agree, that sampling draws from the density it claims (χ²), that the density integrates to
//! one, reciprocity, and energy bounds.
//!
//! A BSDF is two files at mirrored paths, `src/bsdf/NAME.rs` (its descriptor `BSDF` and its Rust
//! twin) and `shaders/bsdf/NAME.wgsl`, plus one line in the registry below. Every WGSL file
//! implements the interface `pathlab::bsdf`, so a kernel binds exactly one of them:
//!
//! ```wgsl
//! struct BsdfParams { base_color: vec3<f32>, metallic: f32, roughness: f32 }
//! struct BsdfSample { wi: vec3<f32>, weight: vec3<f32>, pdf: f32 }
//! fn bsdf_eval(m: BsdfParams, wo: vec3<f32>, wi: vec3<f32>) -> vec3<f32>
//! fn bsdf_pdf(m: BsdfParams, wo: vec3<f32>, wi: vec3<f32>) -> f32
//! fn bsdf_sample(m: BsdfParams, wo: vec3<f32>, u: vec3<f32>) -> BsdfSample
//! const BSDF_LOBES: u32   // 1: bsdf_sample ignores u.x, and the integrator does not draw it
//! ```
//!
//! # Conventions
//! Everything is in the local shading frame: the shading normal is +Z, `wo` (towards the viewer)
//! and `wi` (towards the light) are unit vectors, `wo.z > 0` is the viewer's side. These BSDFs
//! reflect only: for `wo.z ≤ 0` or `wi.z ≤ 0` the value and the density are 0 and `bsdf_sample`
//! gives no sample.
//! - `bsdf_eval` is f(wo, wi)·|cos θi| (the cosine included).
//! - `bsdf_pdf` is the solid-angle density of the directions `bsdf_sample` draws.
//! - `bsdf_sample` takes three uniforms in [0, 1): `u.x` picks the lobe (ignored by one-lobe
//!   BSDFs), `u.yz` place the direction. It returns `wi`, `weight` = f·cos/pdf and `pdf`;
//!   `pdf = 0` means no sample (weight and wi are then 0): the path ends. The densities of the
//!   samples that are drawn may integrate to less than one (microfacet reflections below the
//!   horizon are dropped, see `metal_rough`).
//!
//! # Quadrature
//! [`hemisphere_quadrature`] integrates over the upper hemisphere with nodes concentrated around
//! the specular peak, deterministically, in f64: directional albedos (`∫ f cos dωi`, the furnace
//! tests), the normalisation of the densities and the χ² tests' expected counts.

pub mod albedo_table;
pub mod lambert;
pub mod metal_rough;

use glam::{DVec3, Vec3};

/// A surface's parameters, the twin of the WGSL `BsdfParams` (32 bytes, std430/storage layout:
/// `base_color` at 0, `metallic` at 12, `roughness` at 16, padded to 32).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct BsdfParams {
    /// Linear RGB base colour: the diffuse albedo of a dielectric, F0 of a metal.
    pub base_color: [f32; 3],
    /// glTF metalness in [0, 1]: the mix between the dielectric and the metal BRDF.
    pub metallic: f32,
    /// glTF perceptual roughness in [0, 1]; the microfacet α is roughness² (floored, see
    /// [`metal_rough::ALPHA_MIN`]).
    pub roughness: f32,
    /// Padding to the WGSL struct's size (its alignment is vec3's 16 bytes).
    pub pad: [f32; 3],
}

impl BsdfParams {
    pub fn new(base_color: Vec3, metallic: f32, roughness: f32) -> Self {
        BsdfParams {
            base_color: base_color.to_array(),
            metallic,
            roughness,
            pad: [0.0; 3],
        }
    }

    pub fn base(&self) -> Vec3 {
        Vec3::from_array(self.base_color)
    }
}

/// A sampled direction, the twin of the WGSL `BsdfSample`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BsdfSample {
    pub wi: Vec3,
    /// f·cos θi / pdf.
    pub weight: Vec3,
    /// The solid-angle density of `wi`; 0 = no sample.
    pub pdf: f32,
}

impl BsdfSample {
    /// No sample.
    pub const NONE: BsdfSample = BsdfSample {
        wi: Vec3::ZERO,
        weight: Vec3::ZERO,
        pdf: 0.0,
    };
}

/// What a BSDF is: its descriptor, defined in the BSDF's own file (`BSDF`), beside the functions
/// that twin its WGSL module.
pub struct BsdfInfo {
    /// Its name on the command line and in files.
    pub name: &'static str,
    /// One line for `--help`.
    pub help: &'static str,
    /// Its WGSL module, under `shaders/`: implements the interface `pathlab::bsdf`.
    pub wgsl: &'static str,
    /// The Rust twins of `bsdf_eval`, `bsdf_pdf` and `bsdf_sample`.
    pub eval: fn(&BsdfParams, Vec3, Vec3) -> Vec3,
    pub pdf: fn(&BsdfParams, Vec3, Vec3) -> f32,
    pub sample: fn(&BsdfParams, Vec3, [f32; 3]) -> BsdfSample,
    /// The microfacet α its density is concentrated by (1 where it has no peak): where
    /// [`hemisphere_quadrature`] puts its nodes.
    pub alpha: fn(&BsdfParams) -> f32,
}

crate::registry! {
    /// Which BSDF a surface uses: the BSDF registry, one line per BSDF.
    pub enum BsdfKind: BsdfInfo, "bsdf" {
        #[default]
        Lambert => lambert::BSDF,
        MetalRough => metal_rough::BSDF,
    }
}

impl BsdfKind {
    /// The path of its WGSL module under `shaders/`.
    pub fn wgsl(self) -> &'static str {
        self.info().wgsl
    }

    /// `bsdf_eval`: f(wo, wi)·|cos θi|.
    pub fn eval(self, m: &BsdfParams, wo: Vec3, wi: Vec3) -> Vec3 {
        (self.info().eval)(m, wo, wi)
    }

    /// `bsdf_pdf`: the solid-angle density of [`BsdfKind::sample`].
    pub fn pdf(self, m: &BsdfParams, wo: Vec3, wi: Vec3) -> f32 {
        (self.info().pdf)(m, wo, wi)
    }

    /// `bsdf_sample`.
    pub fn sample(self, m: &BsdfParams, wo: Vec3, u: [f32; 3]) -> BsdfSample {
        (self.info().sample)(m, wo, u)
    }

    /// Directional albedo A(wo) = ∫ f(wo, wi) cos θi dωi per channel, by
    /// [`hemisphere_quadrature`] of the f32 twin's `eval` (summed in f64) with `n` nodes per
    /// side. With n = 512 it is within 2·10⁻⁴ of the exact value (tests/bsdf.rs
    /// `quadrature_is_accurate`: Lambert's exact albedo, and n = 512 against n = 2048 from
    /// roughness 0 to 1, normal and grazing; measured under 10⁻⁵).
    pub fn albedo(self, m: &BsdfParams, wo: Vec3, n: usize) -> DVec3 {
        let mut a = DVec3::ZERO;
        hemisphere_quadrature((self.info().alpha)(m) as f64, wo.as_dvec3(), n, |wi, w| {
            a += self.eval(m, wo, wi.as_vec3()).as_dvec3() * w;
        });
        a
    }

    /// ∫ pdf dωi over the upper hemisphere (where it is nonzero), by [`hemisphere_quadrature`].
    pub fn pdf_integral(self, m: &BsdfParams, wo: Vec3, n: usize) -> f64 {
        let mut s = 0.0;
        hemisphere_quadrature((self.info().alpha)(m) as f64, wo.as_dvec3(), n, |wi, w| {
            s += self.pdf(m, wo, wi.as_vec3()) as f64 * w;
        });
        s
    }
}

/// GGX (Trowbridge–Reitz) normal distribution D(h) in f64 (isotropic α), the quadrature's
/// node density: 1 / (π α² ((hx² + hy²)/α² + hz²)²).
pub fn ggx_d_f64(alpha: f64, h: DVec3) -> f64 {
    let a2 = alpha * alpha;
    let t = (h.x * h.x + h.y * h.y) / a2 + h.z * h.z;
    1.0 / (std::f64::consts::PI * a2 * t * t)
}

/// Deterministic quadrature over the upper hemisphere z > 0 for integrands with a GGX-shaped
/// peak of width `alpha` around the mirror direction of `wo` (and a smooth remainder): calls
/// `visit(wi, weight)` for every node, so that Σ weight·g(wi) ≈ ∫_{z>0} g(wi) dωi.
///
/// Two node sets share the integral by the balance heuristic (multi-sample MIS, with midpoint
/// grids instead of random points):
/// - a (cos θ, φ) midpoint grid of `n` × `2n` cells of the hemisphere, density t = 1 / 2π;
/// - an `n` × `n` midpoint grid of the GGX normal-distribution map (u, v) ↦ h with
///   tan²θh = α² u / (1 − u), φh = 2πv (the density D(h) cos θh in h; the grid is uniform in
///   q = 1 − √(1 − u) so that the tail of D is not lumped into one cell), reflected about h:
///   wi = 2 (wo·h) h − wo, density s(wi) = D(h) cos θh / (4 wo·h) (nodes with wo·h ≤ 0 or
///   wi.z ≤ 0 are dropped; there s is taken as 0).
///
/// Each node's weight is (its cell's measure) · (its set's density) / (s + t), so both sets
/// together weigh every direction by one and each integrand g/(s + t) is bounded wherever
/// g ≲ s + t. The (cos θ, φ) grid's cells are exact subdivisions of any coarser (cos θ, φ) grid
/// whose sizes divide (n, 2n): a χ² test's bins.
pub fn hemisphere_quadrature(alpha: f64, wo: DVec3, n: usize, mut visit: impl FnMut(DVec3, f64)) {
    use std::f64::consts::PI;
    let t = 0.5 / PI;
    let s_of = |wi: DVec3| -> f64 {
        let hh = wo + wi;
        let l = hh.length();
        if l <= 0.0 {
            return 0.0;
        }
        let h = hh / l;
        let oh = wo.dot(h);
        if h.z <= 0.0 || oh <= 0.0 {
            return 0.0;
        }
        ggx_d_f64(alpha, h) * h.z / (4.0 * oh)
    };
    // The (cos θ, φ) grid.
    let (nz, np) = (n, 2 * n);
    let cell = (1.0 / nz as f64) * (2.0 * PI / np as f64);
    for i in 0..nz {
        let z = (i as f64 + 0.5) / nz as f64;
        let r = (1.0 - z * z).max(0.0).sqrt();
        for j in 0..np {
            let phi = (j as f64 + 0.5) * 2.0 * PI / np as f64;
            let wi = DVec3::new(r * phi.cos(), r * phi.sin(), z);
            visit(wi, cell * t / (s_of(wi) + t));
        }
    }
    // The GGX normal-distribution grid, in q with u = 1 − (1 − q)² (du = 2 (1 − q) dq) so that
    // the last cell, which stands for the whole tail of D, holds a mass of 1/n² only.
    for i in 0..n {
        let q = (i as f64 + 0.5) / n as f64;
        let u = 1.0 - (1.0 - q) * (1.0 - q);
        let cell = 2.0 * (1.0 - q) / (n * n) as f64;
        let tan2 = alpha * alpha * u / (1.0 - u);
        let cos_t = 1.0 / (1.0 + tan2).sqrt();
        let sin_t = (1.0 - cos_t * cos_t).max(0.0).sqrt();
        for j in 0..n {
            let phi = (j as f64 + 0.5) * 2.0 * PI / n as f64;
            let h = DVec3::new(sin_t * phi.cos(), sin_t * phi.sin(), cos_t);
            let oh = wo.dot(h);
            if oh <= 0.0 {
                continue;
            }
            let wi = h * (2.0 * oh) - wo;
            if wi.z <= 0.0 {
                continue;
            }
            let wi = wi.normalize();
            let s = s_of(wi);
            if s > 0.0 {
                visit(wi, cell / (s + t));
            }
        }
    }
}
