//! BSDFs (src/bsdf/): the WGSL twins compute what the Rust twins compute; `bsdf_sample` draws
//! from the density `bsdf_pdf` claims (Pearson's χ² at significance α = 10⁻⁴, fixed seeds) and
//! the test rejects wrong densities; the density integrates to one (less the reflections below
//! the horizon that sampling drops) and vanishes below the horizon; the BRDF is reciprocal;
//! directional albedos are at most one (and, with the energy compensation, close to one for
//! white surfaces); the albedo table is current and matches fresh quadrature; the mean sample weight is the albedo (within 4 standard
//! errors plus the quadrature's tolerance); Lambert's weight is its base colour exactly.
//!
//! Integrals over the hemisphere are by `pathlab::bsdf::hemisphere_quadrature` (deterministic,
//! f64 sums of the f32 twins), whose error `quadrature_is_accurate` bounds.

mod common;

use glam::Vec3;
use pathlab::bsdf::albedo_table::{self, AlbedoTable};
use pathlab::bsdf::metal_rough::{self, alpha, ggx_d, smith_root, specular_probability};
use pathlab::bsdf::{hemisphere_quadrature, BsdfKind, BsdfParams};
use pathlab::gpu::util::{
    compute_pipeline, read_pod, run_once, storage_buffer, storage_buffer_zeroed,
};
use pathlab::sampler::independent::{pcg4d, u32_to_unit};
use std::f64::consts::PI;

const MR: BsdfKind = BsdfKind::MetalRough;

// ---------------------------------------------------------------------------------------------
// Shared helpers
// ---------------------------------------------------------------------------------------------

/// Deterministic uniforms in [0, 1)³ from the pcg4d hash (seed `seed`, draw `i`).
fn uniform3(seed: u32, i: usize) -> [f32; 3] {
    let h = pcg4d([i as u32, seed, 0xb5df, 29]);
    [u32_to_unit(h[0]), u32_to_unit(h[1]), u32_to_unit(h[2])]
}

/// The unit direction with cosine `z` and azimuth `phi`.
fn dir(z: f32, phi: f32) -> Vec3 {
    let r = (1.0 - z * z).max(0.0).sqrt();
    Vec3::new(r * phi.cos(), r * phi.sin(), z)
}

fn params(base: f32, metallic: f32, roughness: f32) -> BsdfParams {
    BsdfParams::new(Vec3::splat(base), metallic, roughness)
}

/// Quadrature nodes per side for the tests' integrals (see `quadrature_is_accurate`).
const QN: usize = 512;

/// The quadrature's stated tolerance at [`QN`] on integrals of size ≤ 1: bounded by
/// `quadrature_is_accurate` (measured there: under 2e-5).
const QUAD_TOL: f64 = 2e-4;

// ---------------------------------------------------------------------------------------------
// 1. The WGSL twins compute what the Rust twins compute
// ---------------------------------------------------------------------------------------------

const TWIN_KERNEL: &str = r#"
#import pathlab::bsdf::{BsdfParams, BsdfSample, bsdf_eval, bsdf_pdf, bsdf_sample}
@group(0) @binding(0) var<storage, read> materials: array<BsdfParams>;
@group(0) @binding(1) var<storage, read> dirs: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read_write> out: array<vec4<f32>>;

@compute @workgroup_size(64)
fn twin_main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if i >= arrayLength(&materials) {
        return;
    }
    let m = materials[i];
    let wo = dirs[3u * i].xyz;
    let wi = dirs[3u * i + 1u].xyz;
    let u = dirs[3u * i + 2u].xyz;
    out[3u * i] = vec4<f32>(bsdf_eval(m, wo, wi), bsdf_pdf(m, wo, wi));
    let s = bsdf_sample(m, wo, u);
    out[3u * i + 1u] = vec4<f32>(s.wi, s.pdf);
    out[3u * i + 2u] = vec4<f32>(s.weight, 0.0);
}
"#;

/// (params, wo, wi, u) cases: roughness 0 / 0.05 / 0.5 / 1 / random × metallic 0 / 0.5 / 1 /
/// random, random base colours (some white or black), viewing cosines from 1 down to 10⁻³, wi
/// random on the sphere or within ~3α of the mirror direction, random u.
fn twin_cases() -> Vec<(BsdfParams, Vec3, Vec3, [f32; 3])> {
    let mut out = Vec::new();
    let mut k = 0;
    let mut next = || {
        k += 1;
        uniform3(100, k)
    };
    for &rough in &[0.0, 0.05, 0.5, 1.0, -1.0] {
        for &metal in &[0.0, 0.5, 1.0, -1.0] {
            for c in 0..20 {
                let r = next();
                let roughness = if rough < 0.0 { r[0] } else { rough };
                let metallic = if metal < 0.0 { r[1] } else { metal };
                let b = next();
                let base = match c % 5 {
                    0 => Vec3::ONE,
                    1 => Vec3::ZERO,
                    _ => Vec3::from_array(b),
                };
                let m = BsdfParams::new(base, metallic, roughness);
                let d = next();
                let mu = [1.0, 0.5, 0.1, 0.01, 1e-3, d[0]][c % 6];
                let wo = dir(mu, 2.0 * std::f32::consts::PI * d[1]);
                let e = next();
                let wi = if c % 3 == 0 {
                    // Near the mirror direction.
                    let a = alpha(&m);
                    let mirror = Vec3::new(-wo.x, -wo.y, wo.z);
                    (mirror + (Vec3::from_array(e) - 0.5) * (6.0 * a)).normalize()
                } else {
                    dir(2.0 * e[0] - 1.0, 2.0 * std::f32::consts::PI * e[1])
                };
                out.push((m, wo, wi, next()));
            }
        }
    }
    out
}

/// |a − b| within 10⁻⁵ of the larger magnitude (plus 10⁻³⁰ so that two zeros or two values
/// in the denormal range agree).
fn close(a: f32, b: f32) -> bool {
    (a - b).abs() <= 1e-5 * a.abs().max(b.abs()) + 1e-30
}

/// For both BSDFs, at 400 cases each: bsdf_eval and bsdf_pdf (relative 10⁻⁵), and
/// bsdf_sample's pdf and weight (relative 10⁻⁵) and wi (10⁻⁵ per component of the unit
/// vector), and whether it gave a sample at all, agree between WGSL and Rust. Also: the WGSL
/// `BsdfParams` has the Rust twin's layout, and Lambert's WGSL weight is base_color exactly.
#[test]
fn wgsl_twins_match_rust_twins() {
    let ctx = common::ctx();
    let cases = twin_cases();
    let materials: Vec<BsdfParams> = cases.iter().map(|c| c.0).collect();
    let dirs: Vec<[f32; 4]> = cases
        .iter()
        .flat_map(|&(_, wo, wi, u)| {
            [
                [wo.x, wo.y, wo.z, 0.0],
                [wi.x, wi.y, wi.z, 0.0],
                [u[0], u[1], u[2], 0.0],
            ]
        })
        .collect();
    for kind in BsdfKind::ALL.iter().copied() {
        let kernel = pathlab::shader::Composition::inline("bsdf twin", TWIN_KERNEL)
            .bind("pathlab::bsdf", kind.wgsl())
            .compose()
            .unwrap();
        assert_eq!(
            kernel.struct_layout("BsdfParams"),
            Some((
                vec![
                    ("base_color".to_string(), 0),
                    ("metallic".to_string(), 12),
                    ("roughness".to_string(), 16)
                ],
                std::mem::size_of::<BsdfParams>() as u32
            )),
            "{kind}: BsdfParams layout"
        );
        let pipeline = compute_pipeline(ctx, "bsdf twin", &kernel, "twin_main").unwrap();
        let m_buf = storage_buffer(
            ctx,
            "bsdf params",
            bytemuck::cast_slice(&materials),
            wgpu::BufferUsages::empty(),
        )
        .unwrap();
        let d_buf = storage_buffer(
            ctx,
            "bsdf dirs",
            bytemuck::cast_slice(&dirs),
            wgpu::BufferUsages::empty(),
        )
        .unwrap();
        let words = cases.len() * 3;
        let out_buf = storage_buffer_zeroed(
            ctx,
            "bsdf outputs",
            (words * 16) as u64,
            wgpu::BufferUsages::COPY_SRC,
        )
        .unwrap();
        let table_buf = storage_buffer(
            ctx,
            "albedo table",
            bytemuck::cast_slice(&albedo_table::TABLE.buffer_data()),
            wgpu::BufferUsages::empty(),
        )
        .unwrap();
        let mut bindings = vec![(0, &m_buf), (1, &d_buf), (2, &out_buf)];
        if kind == MR {
            bindings.push((albedo_table::BINDING, &table_buf));
        }
        run_once(
            ctx,
            &pipeline,
            0,
            &bindings,
            [cases.len().div_ceil(64) as u32, 1, 1],
        )
        .unwrap();
        let gpu: Vec<[f32; 4]> = read_pod(ctx, &out_buf, words).unwrap();
        let (mut worst_rel, mut worst_wi, mut samples) = (0.0f32, 0.0f32, 0);
        let rel = |a: f32, b: f32| {
            if a == b {
                0.0
            } else {
                (a - b).abs() / a.abs().max(b.abs())
            }
        };
        for (k, &(m, wo, wi, u)) in cases.iter().enumerate() {
            let what = format!("{kind} case {k}: {m:?} wo {wo} wi {wi} u {u:?}");
            let (e, p) = (kind.eval(&m, wo, wi), kind.pdf(&m, wo, wi));
            let s = kind.sample(&m, wo, u);
            let g = &gpu[3 * k..3 * k + 3];
            for c in 0..3 {
                assert!(close(e[c], g[0][c]), "{what}: eval {e} vs {:?}", g[0]);
                worst_rel = worst_rel.max(rel(e[c], g[0][c]));
            }
            assert!(close(p, g[0][3]), "{what}: pdf {p} vs {}", g[0][3]);
            worst_rel = worst_rel.max(rel(p, g[0][3]));
            assert_eq!(s.pdf > 0.0, g[1][3] > 0.0, "{what}: sample {s:?} vs {g:?}");
            if s.pdf > 0.0 {
                samples += 1;
                assert!(close(s.pdf, g[1][3]), "{what}: sample {s:?} vs {g:?}");
                worst_rel = worst_rel.max(rel(s.pdf, g[1][3]));
                for c in 0..3 {
                    assert!(close(s.weight[c], g[2][c]), "{what}: sample {s:?} vs {g:?}");
                    worst_rel = worst_rel.max(rel(s.weight[c], g[2][c]));
                    assert!(
                        (s.wi[c] - g[1][c]).abs() <= 1e-5,
                        "{what}: sample {s:?} vs {g:?}"
                    );
                    worst_wi = worst_wi.max((s.wi[c] - g[1][c]).abs());
                }
                if kind == BsdfKind::Lambert {
                    assert_eq!(Vec3::new(g[2][0], g[2][1], g[2][2]), m.base(), "{what}");
                }
            }
        }
        println!(
            "{kind}: {} cases, {samples} samples; largest relative |WGSL − Rust| {worst_rel:.2e}, \
             largest |Δwi| {worst_wi:.2e}",
            cases.len()
        );
    }
}

// ---------------------------------------------------------------------------------------------
// 2. χ²: bsdf_sample draws from bsdf_pdf
// ---------------------------------------------------------------------------------------------

/// Samples per χ² test.
const N: usize = 400_000;

/// (cos θ, φ) bins over the upper hemisphere; they divide the quadrature's (n, 2n) grid.
const ZB: usize = 16;
const PB: usize = 32;
/// Quadrature nodes per side for the expected counts.
const CHI_QN: usize = 1024;

/// [`common::chi2::chi2_test`] over this file's `N` samples.
fn chi2_test(name: &str, observed: &[u64], expected: &[f64]) {
    common::chi2::chi2_test(name, N, observed, expected);
}

fn bin_of(d: Vec3) -> usize {
    let z = (d.z as f64).clamp(0.0, 1.0 - 1e-12);
    let phi = (d.y as f64).atan2(d.x as f64).rem_euclid(2.0 * PI);
    let i = ((z * ZB as f64) as usize).min(ZB - 1);
    let j = ((phi / (2.0 * PI) * PB as f64) as usize).min(PB - 1);
    i * PB + j
}

/// Expected counts per bin of N draws from `pdf`, plus a last bin "no sample" holding the rest
/// of N. With `match_total`, the density is first scaled to the mass of `kind`'s own pdf (so
/// a wrong pdf differs in shape only).
fn expected_counts(
    kind: BsdfKind,
    m: &BsdfParams,
    wo: Vec3,
    pdf: &dyn Fn(Vec3) -> f32,
    match_total: bool,
) -> Vec<f64> {
    let mut e = vec![0.0; ZB * PB + 1];
    let a = (kind.info().alpha)(m) as f64;
    hemisphere_quadrature(a, wo.as_dvec3(), CHI_QN, |wi, w| {
        let wi = wi.as_vec3();
        e[bin_of(wi)] += N as f64 * w * pdf(wi) as f64;
    });
    if match_total {
        let own = N as f64 * kind.pdf_integral(m, wo, CHI_QN);
        let got: f64 = e.iter().sum();
        e.iter_mut().for_each(|x| *x *= own / got);
    }
    let upper: f64 = e.iter().sum();
    e[ZB * PB] = (N as f64 - upper).max(0.0);
    e
}

/// Draws N samples of `kind` at (m, wo) and tests their bins (and the count of no-samples)
/// against the expected counts of `pdf`. Every sample must be a unit vector above the horizon
/// whose `pdf` field equals bsdf_pdf at it to 10⁻³ relative (the sample evaluates D at its own
/// half vector, see src/bsdf/metal_rough.rs).
fn chi2_case(
    name: &str,
    kind: BsdfKind,
    m: &BsdfParams,
    wo: Vec3,
    pdf: &dyn Fn(Vec3) -> f32,
    match_total: bool,
    seed: u32,
) {
    let mut counts = vec![0u64; ZB * PB + 1];
    for k in 0..N {
        let s = kind.sample(m, wo, uniform3(seed, k));
        if s.pdf == 0.0 {
            counts[ZB * PB] += 1;
            continue;
        }
        assert!(
            (s.wi.length() - 1.0).abs() < 1e-5 && s.wi.z > 0.0,
            "{name}: sample {s:?} off the hemisphere"
        );
        let p = kind.pdf(m, wo, s.wi);
        assert!(
            (p - s.pdf).abs() <= 1e-3 * p,
            "{name}: sample {s:?}, bsdf_pdf {p}"
        );
        counts[bin_of(s.wi)] += 1;
    }
    chi2_test(
        name,
        &counts,
        &expected_counts(kind, m, wo, pdf, match_total),
    );
}

/// The χ² cases: (name, kind, params, wo).
fn chi2_sets() -> Vec<(&'static str, BsdfKind, BsdfParams, Vec3)> {
    let colour = BsdfParams::new(Vec3::new(0.9, 0.6, 0.3), 0.5, 0.05);
    vec![
        ("metal r0.3 μ0.7", MR, params(1.0, 1.0, 0.3), dir(0.7, 0.4)),
        (
            "dielectric r0.3 μ0.5",
            MR,
            params(0.8, 0.0, 0.3),
            dir(0.5, 1.0),
        ),
        ("half-metal r0.05 μ0.8", MR, colour, dir(0.8, 2.0)),
        ("metal r1 μ0.5", MR, params(1.0, 1.0, 1.0), dir(0.5, 3.0)),
        (
            "dielectric r1 μ0.9",
            MR,
            params(0.5, 0.0, 1.0),
            dir(0.9, 4.0),
        ),
        (
            "grazing metal r0.3 μ0.1",
            MR,
            params(1.0, 1.0, 0.3),
            dir(0.1, 5.0),
        ),
        (
            "grazing dielectric r0.05 μ0.15",
            MR,
            params(0.7, 0.0, 0.05),
            dir(0.15, 0.2),
        ),
        (
            "grazing dielectric r1 μ0.05",
            MR,
            params(0.7, 0.0, 1.0),
            dir(0.05, 0.7),
        ),
        (
            "lambert μ0.6",
            BsdfKind::Lambert,
            params(0.7, 0.0, 0.5),
            dir(0.6, 0.1),
        ),
    ]
}

/// bsdf_sample against bsdf_pdf, χ² at α = 10⁻⁴ over 16 × 32 (cos θ, φ) bins plus a "no
/// sample" bin (reflections below the horizon), 400 000 samples per case, expected counts by
/// the quadrature (1024 nodes per side).
#[test]
fn sample_matches_pdf_chi_square() {
    for (seed, (name, kind, m, wo)) in chi2_sets().into_iter().enumerate() {
        chi2_case(
            name,
            kind,
            &m,
            wo,
            &|wi| kind.pdf(&m, wo, wi),
            false,
            seed as u32,
        );
    }
}

/// The χ² test has power: against densities with the same total mass but a common mistake's
/// shape it fails (each at α = 10⁻⁴): the specular density without the reflection's Jacobian
/// 1 / (4 wo·h) (i.e. D_v(h) itself), and the normal distribution's reflection density
/// D(h) cos θh / (4 wo·h) in place of the visible normals' (at a grazing wo).
#[test]
fn chi_square_rejects_wrong_pdfs() {
    let mixture = |m: &BsdfParams, wo: Vec3, wi: Vec3, spec: f32| {
        let ps = specular_probability(m, wo.z);
        ps * spec + (1.0 - ps) * wi.z.max(0.0) / std::f32::consts::PI
    };
    let half = |wo: Vec3, wi: Vec3| (wo + wi).normalize();
    let m = params(1.0, 1.0, 0.3);
    let wo = dir(0.7, 0.4);
    let no_jacobian = |wi: Vec3| {
        if wi.z <= 0.0 {
            return 0.0;
        }
        let h = half(wo, wi);
        let a = alpha(&m);
        // D_v(h) = G1(wo) (wo·h) D(h) / wo.z = 2 (wo·h) D / (wo.z + √(…)).
        let dv = 2.0 * wo.dot(h) * ggx_d(a, h) / (wo.z + smith_root(a, wo.z));
        mixture(&m, wo, wi, dv)
    };
    let r =
        std::panic::catch_unwind(|| chi2_case("no Jacobian", MR, &m, wo, &no_jacobian, true, 50));
    assert!(r.is_err(), "the pdf without 1/(4 wo·h) must fail");

    let m = params(0.8, 0.0, 0.5);
    let wo = dir(0.3, 1.3);
    let ndf = |wi: Vec3| {
        if wi.z <= 0.0 {
            return 0.0;
        }
        let h = half(wo, wi);
        mixture(&m, wo, wi, ggx_d(alpha(&m), h) * h.z / (4.0 * wo.dot(h)))
    };
    let r = std::panic::catch_unwind(|| chi2_case("NDF for VNDF", MR, &m, wo, &ndf, true, 51));
    assert!(
        r.is_err(),
        "the NDF's density must fail for the VNDF's samples"
    );
}

// ---------------------------------------------------------------------------------------------
// 3. The density integrates to one and vanishes below the horizon
// ---------------------------------------------------------------------------------------------

/// ∫ g over the lower hemisphere by a (cos θ, φ) midpoint grid of n × 2n cells.
fn lower_hemisphere_integral(g: &dyn Fn(Vec3) -> f32, n: usize) -> f64 {
    let (dz, dp) = (1.0 / n as f64, PI / n as f64);
    let mut s = 0.0;
    for i in 0..n {
        for j in 0..2 * n {
            let z = -(i as f64 + 0.5) * dz;
            let phi = (j as f64 + 0.5) * dp;
            s += g(dir(z as f32, phi as f32)) as f64;
        }
    }
    s * dz * dp
}

/// For each case: ∫ bsdf_pdf over the upper hemisphere plus the mass sampling drops (p_s × the
/// visible-normal reflection density's mass below the horizon, a 1024 × 2048 midpoint grid of
/// the lower hemisphere) is 1 within 10⁻³ (the quadrature's tolerance is 2·10⁻⁴; the lower
/// grid's error on a smooth density of mass ≤ 0.3 is below 10⁻⁴), and the dropped mass is at
/// most 0.3; Lambert's integrates to 1 within 2·10⁻⁴. bsdf_pdf and bsdf_eval are 0 for every wi
/// on a grid of the lower hemisphere and for wo below the horizon, where bsdf_sample gives no
/// sample.
#[test]
fn pdf_integrates_to_one_and_vanishes_below_the_horizon() {
    let cases = [
        (MR, params(1.0, 1.0, 0.0), dir(0.6, 0.3)),
        (MR, params(1.0, 1.0, 0.05), dir(0.1, 0.3)),
        (MR, params(0.5, 0.0, 0.05), dir(0.9, 1.3)),
        (MR, params(1.0, 1.0, 0.3), dir(0.2, 2.3)),
        (MR, params(0.8, 0.5, 0.5), dir(0.5, 0.3)),
        (MR, params(1.0, 1.0, 1.0), dir(0.05, 4.3)),
        (MR, params(0.3, 0.0, 1.0), dir(1.0, 0.0)),
        (BsdfKind::Lambert, params(0.5, 0.0, 0.5), dir(0.3, 0.3)),
    ];
    for (kind, m, wo) in cases {
        let upper = kind.pdf_integral(&m, wo, CHI_QN);
        let dropped = if kind == MR {
            specular_probability(&m, wo.z) as f64
                * lower_hemisphere_integral(
                    &|wi| metal_rough::vndf_reflection_pdf(&m, wo, wi),
                    CHI_QN,
                )
        } else {
            0.0
        };
        println!(
            "{kind} {m:?} μ {:.2}: ∫ pdf = {upper:.6}, dropped {dropped:.6}, sum − 1 = {:.2e}",
            wo.z,
            upper + dropped - 1.0
        );
        let tol = if kind == MR { 1e-3 } else { QUAD_TOL };
        assert!(
            (upper + dropped - 1.0).abs() < tol && dropped <= 0.3,
            "{kind} {m:?} wo {wo}: ∫ pdf = {upper}, dropped {dropped}"
        );
        for i in 0..40 {
            for j in 0..40 {
                let wi = dir(-(i as f32 + 0.5) / 40.0, j as f32 * 0.157);
                assert_eq!(kind.pdf(&m, wo, wi), 0.0);
                assert_eq!(kind.eval(&m, wo, wi), Vec3::ZERO);
                let below = Vec3::new(wo.x, wo.y, -wo.z);
                assert_eq!(kind.pdf(&m, below, -wi), 0.0);
                assert_eq!(kind.eval(&m, below, -wi), Vec3::ZERO);
                assert_eq!(kind.sample(&m, below, uniform3(7, i * 40 + j)).pdf, 0.0);
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// 4. Reciprocity
// ---------------------------------------------------------------------------------------------

/// eval(wo, wi)/cos θi = eval(wi, wo)/cos θo to 10⁻⁴ relative (f32), per channel, at 20 000
/// random pairs above the horizon (cosines down to 10⁻³) over random parameters including
/// roughness 0.
#[test]
fn brdf_is_reciprocal() {
    for kind in BsdfKind::ALL.iter().copied() {
        let mut worst = 0.0f32;
        for k in 0..20_000 {
            let r = uniform3(200, k);
            let roughness = [0.0, 0.05, 0.5, 1.0, r[0]][k % 5];
            let m = BsdfParams::new(Vec3::from_array(uniform3(201, k)), r[1], roughness);
            let a = uniform3(202, k);
            let b = uniform3(203, k);
            let tau = 2.0 * std::f32::consts::PI;
            let wo = dir(a[0].max(1e-3), tau * a[1]);
            let wi = dir(b[0].max(1e-3), tau * b[1]);
            let f = kind.eval(&m, wo, wi) / wi.z;
            let g = kind.eval(&m, wi, wo) / wo.z;
            for c in 0..3 {
                let d = (f[c] - g[c]).abs() / f[c].abs().max(g[c].abs()).max(1e-30);
                worst = worst.max(d);
                assert!(d <= 1e-4, "{kind} {m:?} wo {wo} wi {wi}: {f} vs {g}");
            }
        }
        println!("{kind}: largest relative reciprocity error {worst:.2e}");
    }
}

// ---------------------------------------------------------------------------------------------
// 5. Energy: albedo ≤ 1, and the mean weight is the albedo
// ---------------------------------------------------------------------------------------------

/// The quadrature's error at QN = 512 nodes per side is within QUAD_TOL = 2·10⁻⁴: Lambert's
/// albedo is its base colour, and metal_rough's albedos at 512 agree with those at 2048 (where
/// the midpoint rule's error is 16 times smaller) at roughness 0, 0.05, 0.3 and 1, normal and
/// grazing.
#[test]
fn quadrature_is_accurate() {
    let a = BsdfKind::Lambert.albedo(&params(0.8, 0.0, 0.0), dir(0.4, 1.0), QN);
    assert!((a.x - 0.8).abs() < QUAD_TOL, "Lambert albedo {a}");
    let mut worst = (a.x - 0.8).abs();
    for (m, mu) in [
        (params(1.0, 1.0, 0.0), 0.9),
        (params(1.0, 1.0, 0.05), 0.1),
        (params(1.0, 0.0, 0.05), 0.5),
        (params(1.0, 0.5, 0.3), 0.3),
        (params(1.0, 1.0, 1.0), 0.05),
        (params(1.0, 0.0, 1.0), 1.0),
    ] {
        let wo = dir(mu, 0.5);
        let coarse = MR.albedo(&m, wo, QN).x;
        let fine = MR.albedo(&m, wo, 4 * QN).x;
        worst = worst.max((coarse - fine).abs());
        assert!(
            (coarse - fine).abs() < QUAD_TOL,
            "{m:?} μ {mu}: {coarse} at {QN}, {fine} at {}",
            4 * QN
        );
    }
    println!("largest quadrature error measured: {worst:.1e}");
}

/// Directional albedos A(μ) = ∫ f cos dωi (by the quadrature) on the grid μ = cos θo ∈ {1, 0.7,
/// 0.5, 0.3, 0.1, 0.03, 0.01} × roughness ∈ {0, 0.05, 0.1, 0.25, 0.5, 0.75, 1} × metallic ∈
/// {0, 0.5, 1}, base_color 1 (the tables are printed, with the dielectric's specular layer
/// alone, base_color 0, for reference):
/// - every one reflects at most 1 + QUAD_TOL (the albedo-scaled layering of the dielectric and
///   the multiple-scattering compensation of the metal, src/bsdf/metal_rough.rs);
/// - and, with the compensation, at least 1 − ENVELOPE_LOSS: the white surfaces reflect what
///   they receive but for what the table's lower envelope gives away (the single-scattering
///   metal alone reflected 0.307 at roughness 1, μ 1).
#[test]
fn directional_albedo_bounds() {
    let mus = [1.0, 0.7, 0.5, 0.3, 0.1, 0.03, 0.01];
    let roughs = [0.0, 0.05, 0.1, 0.25, 0.5, 0.75, 1.0];
    let mut failures = Vec::new();
    let (mut worst, mut least) = ((0.0f64, String::new()), (2.0f64, String::new()));
    for (label, base, metallic) in [
        ("metal", 1.0, 1.0),
        ("half metal", 1.0, 0.5),
        ("dielectric", 1.0, 0.0),
        ("dielectric specular layer (base 0)", 0.0, 0.0),
    ] {
        println!("{label}: albedo by roughness (rows) and μ (columns {mus:?})");
        for rough in roughs {
            let row: Vec<f64> = mus
                .iter()
                .map(|&mu| {
                    MR.albedo(&params(base, metallic, rough), dir(mu, 0.0), QN)
                        .x
                })
                .collect();
            println!(
                "  r {rough:4}: {}",
                row.iter()
                    .map(|a| format!("{a:.4}"))
                    .collect::<Vec<_>>()
                    .join("  ")
            );
            for (a, mu) in row.iter().zip(mus) {
                let what = format!("{label} r {rough} μ {mu}: {a:.5}");
                if *a > 1.0 + QUAD_TOL {
                    failures.push(what.clone());
                }
                if base == 1.0 {
                    if *a > worst.0 {
                        worst = (*a, what.clone());
                    }
                    if *a < least.0 {
                        least = (*a, what.clone());
                    }
                    if *a < 1.0 - ENVELOPE_LOSS {
                        failures.push(format!("below 1 − {ENVELOPE_LOSS}: {what}"));
                    }
                }
            }
        }
    }
    println!("largest albedo (base 1): {}; least: {}", worst.1, least.1);
    println!("summary (μ = 1 / 0.5 / 0.1):");
    for (label, metallic, rough) in [
        ("metal r 0.05", 1.0, 0.05),
        ("metal r 0.5", 1.0, 0.5),
        ("metal r 1", 1.0, 1.0),
        ("white dielectric r 0.5", 0.0, 0.5),
    ] {
        let a: Vec<String> = [1.0, 0.5, 0.1]
            .iter()
            .map(|&mu| {
                let a = MR.albedo(&params(1.0, metallic, rough), dir(mu, 0.0), QN).x;
                format!("{a:.4}")
            })
            .collect();
        println!("  {label:24}: {}", a.join(" / "));
    }
    assert!(failures.is_empty(), "albedo out of bounds: {failures:?}");
}

/// How far below 1 a white surface's albedo may fall on `directional_albedo_bounds`' grid: the
/// energy the table's lower envelope gives away.
const ENVELOPE_LOSS: f64 = 0.02;

/// The expected-value identity E[weight] = ∫ f cos dωi: the mean of 200 000 sample weights
/// (per channel, no-samples counting 0) is within 4 standard errors (the weights' sample
/// standard deviation / √N) plus QUAD_TOL of the quadrature's albedo, for coloured and white
/// parameters from roughness 0 to 1, normal and grazing.
#[test]
fn mean_sample_weight_is_the_albedo() {
    let n = 200_000;
    let colour = Vec3::new(0.9, 0.5, 0.2);
    let cases = [
        (MR, BsdfParams::new(colour, 1.0, 0.0), 0.8),
        (MR, BsdfParams::new(colour, 0.0, 0.05), 0.4),
        (MR, BsdfParams::new(colour, 0.5, 0.3), 0.1),
        (MR, BsdfParams::new(colour, 0.3, 0.6), 0.6),
        (MR, params(1.0, 1.0, 1.0), 0.2),
        (MR, params(1.0, 0.0, 1.0), 0.03),
        (MR, params(1.0, 0.0, 0.5), 1.0),
        (BsdfKind::Lambert, BsdfParams::new(colour, 0.0, 0.0), 0.5),
    ];
    for (c, (kind, m, mu)) in cases.into_iter().enumerate() {
        let wo = dir(mu, 0.9);
        let albedo = kind.albedo(&m, wo, QN);
        let (mut s, mut s2) = (glam::DVec3::ZERO, glam::DVec3::ZERO);
        for k in 0..n {
            let w = kind
                .sample(&m, wo, uniform3(300 + c as u32, k))
                .weight
                .as_dvec3();
            s += w;
            s2 += w * w;
        }
        let mean = s / n as f64;
        let se = ((s2 / n as f64 - mean * mean).max(glam::DVec3::ZERO) / n as f64).sqrt();
        println!(
            "{kind} {m:?} μ {mu}: mean weight {mean:.5}, albedo {albedo:.5}, se {:.1e}",
            se.max_element()
        );
        for ch in 0..3 {
            assert!(
                (mean[ch] - albedo[ch]).abs() <= 4.0 * se[ch] + QUAD_TOL,
                "{kind} {m:?} μ {mu}: channel {ch}: mean weight {} vs albedo {} (se {})",
                mean[ch],
                albedo[ch],
                se[ch]
            );
        }
    }
}

// ---------------------------------------------------------------------------------------------
// 6. Lambert
// ---------------------------------------------------------------------------------------------

/// Lambert's sample weight is base_color bit for bit (the Rust twin; the WGSL twin's is checked
/// in `wgsl_twins_match_rust_twins`), its pdf is cos θi / π, and eval / pdf is base_color to
/// an ulp or two.
#[test]
fn lambert_weight_is_base_color_exactly() {
    let kind = BsdfKind::Lambert;
    for k in 0..10_000 {
        let m = BsdfParams::new(Vec3::from_array(uniform3(400, k)), 0.3, 0.7);
        let wo = dir(uniform3(401, k)[0].max(1e-3), 1.0);
        let s = kind.sample(&m, wo, uniform3(402, k));
        assert!(s.pdf > 0.0);
        assert_eq!(s.weight, m.base());
        assert_eq!(s.pdf, kind.pdf(&m, wo, s.wi));
        let q = kind.eval(&m, wo, s.wi) / s.pdf;
        assert!(
            (q - m.base()).abs().max_element() <= 4e-7,
            "{q} vs {}",
            m.base()
        );
    }
}

// ---------------------------------------------------------------------------------------------
// 7. The albedo table (src/bsdf/albedo_table.rs)
// ---------------------------------------------------------------------------------------------

/// Quadrature nodes per side for generating the table: the tests' own QN, so that the
/// envelope holds against the quadrature the albedo tests use.
const TABLE_QN: usize = 512;

/// The committed `shaders/bsdf/albedo_table.wgsl` is what `albedo_table::generate` makes now:
/// its numbers equal the regenerated ones (to one unit in the 6th significant digit, for libm
/// differences between machines), the file is exactly what `AlbedoTable::wgsl` writes of its
/// own numbers (no hand edits), and the embedded copy the twins use is that file. With
/// `PATHLAB_REGENERATE=1` it rewrites the file instead.
#[test]
fn albedo_table_is_current() {
    assert_eq!(metal_rough::ALPHA_MIN.sqrt(), albedo_table::SQRT_ALPHA_MIN);
    let start = std::time::Instant::now();
    let g = albedo_table::generate(TABLE_QN);
    println!(
        "generated the albedo table in {:.1} s; the envelope lowered a complement by at most \
         {:.2e}",
        start.elapsed().as_secs_f64(),
        g.largest_lowering
    );
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("shaders")
        .join(albedo_table::WGSL);
    if std::env::var("PATHLAB_REGENERATE").as_deref() == Ok("1") {
        std::fs::write(&path, g.table.wgsl()).unwrap();
        println!("wrote {}", path.display());
        return;
    }
    let committed = std::fs::read_to_string(&path).unwrap();
    let parsed = AlbedoTable::parse(&committed).unwrap();
    assert!(
        parsed.wgsl() == committed,
        "{} is not what AlbedoTable::wgsl writes (edited by hand?); regenerate it with \
         PATHLAB_REGENERATE=1 cargo test --release --test bsdf albedo_table_is_current",
        path.display()
    );
    assert_eq!(
        *albedo_table::TABLE,
        parsed,
        "the embedded table is not the file (rebuild)"
    );
    let near = |a: f32, b: f32| (a - b).abs() <= 1.5e-5 * a.abs().max(b.abs()) + 1e-12;
    for (k, (a, b)) in parsed
        .complement
        .iter()
        .zip(&g.table.complement)
        .chain(parsed.average.iter().zip(&g.table.average))
        .enumerate()
    {
        assert!(
            near(a[0], b[0]) && near(a[1], b[1]),
            "entry {k}: committed {a:?}, regenerated {b:?}: the table is stale; regenerate it \
             with PATHLAB_REGENERATE=1 cargo test --release --test bsdf albedo_table_is_current"
        );
    }
}

/// The table against fresh quadrature (QN = 512, f64) at points between the nodes: the cell
/// centres and the midpoints of the cells' edges (in (√μ, y)) of every 3rd cell row and
/// column, plus the first two cell columns (the most grazing) throughout. The table's
/// complement is a lower envelope: it exceeds the true complement by at most ENVELOPE_SLACK
/// (quadrature noise), and falls below it by at most INTERPOLATION_ERROR for μ ≥ 0.01 and
/// GRAZING_INTERPOLATION_ERROR below. Also: the tabulated average is the cosine-weighted
/// average of the interpolated table at off-grid α (the identity the energy balance rests on).
#[test]
fn albedo_table_matches_quadrature_off_grid() {
    let t = &*albedo_table::TABLE;
    let mut worst = [
        (0.0f64, String::new()),
        (0.0f64, String::new()),
        (0.0f64, String::new()),
    ];
    let mut points = Vec::new();
    for j in 0..31 {
        for i in 0..31 {
            if (i % 3 == 0 && j % 3 == 0) || i < 2 {
                for (a, b) in [(0.5, 0.5), (0.5, 0.0), (0.0, 0.5)] {
                    points.push((i as f64 + a, j as f64 + b));
                }
            }
        }
    }
    for (x, y) in points {
        let mu = albedo_table::node_mu(x).max(albedo_table::MU_LIMIT);
        let alpha = albedo_table::node_alpha(y);
        let e = albedo_table::specular_albedos(mu, alpha, QN);
        let c = t.complement(mu as f32, alpha as f32);
        for k in 0..2 {
            let d = c[k] as f64 - (1.0 - e[k]);
            let what = format!(
                "layer {k} μ {mu:.5} α {alpha:.5}: table {:.5}, quadrature {:.5}",
                c[k],
                1.0 - e[k]
            );
            let (slot, bound, slack) = if mu >= 0.01 {
                (0, INTERPOLATION_ERROR, ENVELOPE_SLACK)
            } else {
                (1, GRAZING_INTERPOLATION_ERROR, GRAZING_ENVELOPE_SLACK)
            };
            assert!(d <= slack, "above the envelope: {what}");
            assert!(-d <= bound, "{what}: error {d:.2e}");
            if -d > worst[slot].0 {
                worst[slot] = (-d, what.clone());
            }
            if d > worst[2].0 {
                worst[2] = (d, what);
            }
        }
    }
    println!(
        "largest interpolation error, μ ≥ 0.01: {:.2e} ({})",
        worst[0].0, worst[0].1
    );
    println!(
        "largest interpolation error, μ < 0.01: {:.2e} ({})",
        worst[1].0, worst[1].1
    );
    println!(
        "largest excess over the truth: {:.2e} ({})",
        worst[2].0, worst[2].1
    );
    // 4 ∫ C(x) x³ dx of the interpolated table at off-grid α, by 3-point Gauss–Legendre per
    // segment (exact for the interpolant), against the interpolated average.
    for k in 0..40 {
        let alpha = albedo_table::node_alpha(0.37 + 0.77 * k as f64) as f32;
        let mut s = glam::DVec2::ZERO;
        for i in 0..31 {
            for (g, w) in [
                (-(0.6f64.sqrt()), 5.0 / 9.0),
                (0.0, 8.0 / 9.0),
                (0.6f64.sqrt(), 5.0 / 9.0),
            ] {
                let x = (i as f64 + 0.5 * (g + 1.0)) / 31.0;
                let c = t.complement((x * x) as f32, alpha).as_dvec2();
                s += c * (4.0 * x * x * x * w * 0.5 / 31.0);
            }
        }
        let avg = t.average_complement(alpha).as_dvec2();
        assert!(
            (s - avg).abs().max_element() < 2e-6,
            "α {alpha}: ∫ {s} vs average {avg}"
        );
    }
}

/// The interpolation error bounds `albedo_table_matches_quadrature_off_grid` states and checks
/// (measured: 1.21e-2 for μ ≥ 0.01, at μ 0.0128, α 0.001; 5.5e-2 below; excess over the truth
/// at most 4.9e-4, at the μ → 0⁺ column).
const INTERPOLATION_ERROR: f64 = 1.5e-2;
const GRAZING_INTERPOLATION_ERROR: f64 = 0.07;
const ENVELOPE_SLACK: f64 = 2e-4;
/// Below μ = 0.01 at small α the quadrature itself is uncertain (at 256 nodes it gave 0.0316
/// where 512 give 0.0235 at μ 0.00026, α 0.0022), so the envelope is only checked to that.
const GRAZING_ENVELOPE_SLACK: f64 = 2e-2;
