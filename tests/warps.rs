//! Warps (src/warp.rs): each draws from the density it claims (Pearson's χ² goodness of fit at
//! significance 10⁻⁴, fixed seeds), each density integrates to 1, every sample lies in its
//! domain, and the WGSL twin (shaders/warp.wgsl) computes what the Rust twin computes.

mod common;

use glam::Vec3;
use pathlab::gpu::util::{
    compute_pipeline, read_pod, run_once, storage_buffer, storage_buffer_zeroed,
};
use pathlab::sampler::independent::pcg4d;
use pathlab::warp::*;
use std::f64::consts::PI;

// ---------------------------------------------------------------------------------------------
// Shared helpers
// ---------------------------------------------------------------------------------------------

/// Samples per χ² test.
const N: usize = 400_000;

/// Deterministic uniforms in [0, 1)² from the pcg4d hash (seed `seed`, sample `i`).
fn uniform2(seed: u32, i: usize) -> [f32; 2] {
    let h = pcg4d([i as u32, seed, 0x5eed, 17]);
    let f = |x: u32| (x >> 8) as f32 * 5.960_464_5e-8;
    [f(h[0]), f(h[1])]
}

/// [`common::chi2::chi2_test`] over this file's `N` samples.
fn chi2_test(name: &str, observed: &[u64], expected: &[f64]) {
    common::chi2::chi2_test(name, N, observed, expected);
}

// ---------------------------------------------------------------------------------------------
// Hemispheres: (cos θ, φ) bins, expected counts by midpoint quadrature of the pdf (dω = dz dφ)
// ---------------------------------------------------------------------------------------------

const ZB: usize = 12;
const PB: usize = 24;

fn dir(z: f64, phi: f64) -> Vec3 {
    let r = (1.0 - z * z).max(0.0).sqrt();
    Vec3::new((r * phi.cos()) as f32, (r * phi.sin()) as f32, z as f32)
}

fn hemisphere_expected(pdf: fn(Vec3) -> f32) -> Vec<f64> {
    let sub = 16;
    let (dz, dp) = (1.0 / ZB as f64, 2.0 * PI / PB as f64);
    let mut e = vec![0.0; ZB * PB];
    for i in 0..ZB {
        for j in 0..PB {
            let mut s = 0.0;
            for a in 0..sub {
                for b in 0..sub {
                    let z = (i as f64 + (a as f64 + 0.5) / sub as f64) * dz;
                    let phi = (j as f64 + (b as f64 + 0.5) / sub as f64) * dp;
                    s += pdf(dir(z, phi)) as f64;
                }
            }
            e[i * PB + j] = N as f64 * s / (sub * sub) as f64 * dz * dp;
        }
    }
    e
}

fn hemisphere_case(name: &str, warp: fn([f32; 2]) -> Vec3, pdf: fn(Vec3) -> f32, seed: u32) {
    let mut counts = vec![0u64; ZB * PB];
    for k in 0..N {
        let d = warp(uniform2(seed, k));
        // (c) in the domain: a unit vector on z ≥ 0.
        assert!(
            (d.length() - 1.0).abs() < 1e-5 && d.z >= 0.0,
            "{name}: sample {d} off the hemisphere"
        );
        assert!(pdf(d) > 0.0, "{name}: sample {d} where the pdf is 0");
        let z = (d.z as f64).clamp(0.0, 1.0 - 1e-12);
        let phi = (d.y as f64).atan2(d.x as f64).rem_euclid(2.0 * PI);
        let i = ((z * ZB as f64) as usize).min(ZB - 1);
        let j = ((phi / (2.0 * PI) * PB as f64) as usize).min(PB - 1);
        counts[i * PB + j] += 1;
    }
    chi2_test(name, &counts, &hemisphere_expected(pdf));
}

/// ∫ pdf dω over the whole sphere by the midpoint rule in (z, φ).
fn sphere_integral(pdf: &dyn Fn(Vec3) -> f32, nz: usize, np: usize) -> f64 {
    let (dz, dp) = (2.0 / nz as f64, 2.0 * PI / np as f64);
    let mut s = 0.0;
    for i in 0..nz {
        for j in 0..np {
            let z = -1.0 + (i as f64 + 0.5) * dz;
            let phi = (j as f64 + 0.5) * dp;
            s += pdf(dir(z, phi)) as f64;
        }
    }
    s * dz * dp
}

#[test]
fn uniform_hemisphere_matches_its_pdf() {
    hemisphere_case(
        "uniform hemisphere",
        uniform_hemisphere,
        uniform_hemisphere_pdf,
        1,
    );
    let total = sphere_integral(&uniform_hemisphere_pdf, 400, 400);
    assert!((total - 1.0).abs() < 1e-3, "∫ pdf = {total}");
}

#[test]
fn cosine_hemisphere_matches_its_pdf() {
    hemisphere_case(
        "cosine hemisphere",
        cosine_hemisphere,
        cosine_hemisphere_pdf,
        2,
    );
    let total = sphere_integral(&cosine_hemisphere_pdf, 400, 400);
    assert!((total - 1.0).abs() < 1e-3, "∫ pdf = {total}");
}

/// The χ² test has power: the cosine warp fails against the uniform pdf.
#[test]
fn chi_square_rejects_the_wrong_pdf() {
    let r = std::panic::catch_unwind(|| {
        hemisphere_case(
            "cosine vs uniform",
            cosine_hemisphere,
            uniform_hemisphere_pdf,
            3,
        )
    });
    assert!(
        r.is_err(),
        "the cosine warp must fail against the uniform pdf"
    );
}

// ---------------------------------------------------------------------------------------------
// Triangles: barycentric bins. The planar triangle is cut into K² congruent sub-triangles
// (cell (i, j) of the (b₁, b₂) grid, lower or upper half); for the spherical triangle the bins
// are the central projections of those sub-triangles, whose solid angles are exact.
// ---------------------------------------------------------------------------------------------

const K: usize = 10;

/// The bin of barycentric (b₁, b₂), and the three corners (in barycentrics) of every bin.
fn bary_bin(b1: f64, b2: f64) -> usize {
    let (x, y) = (b1 * K as f64, b2 * K as f64);
    let (i, j) = (
        (x.floor() as usize).min(K - 1),
        (y.floor() as usize).min(K - 1),
    );
    let upper = x - i as f64 + (y - j as f64) > 1.0 && i + j < K - 1;
    let (i, j) = if i + j > K - 1 {
        // Rounding just outside the triangle: the nearest lower cell on the diagonal.
        (i.min(K - 1 - j.min(K - 1)), j.min(K - 1))
    } else {
        (i, j)
    };
    cell_index(i, j, upper)
}

fn cell_index(i: usize, j: usize, upper: bool) -> usize {
    2 * (i * K + j) + upper as usize
}

fn bary_cells() -> Vec<(usize, [[f64; 2]; 3])> {
    let k = K as f64;
    let mut out = Vec::new();
    for i in 0..K {
        for j in 0..K - i {
            let (x, y) = (i as f64 / k, j as f64 / k);
            out.push((
                cell_index(i, j, false),
                [[x, y], [x + 1.0 / k, y], [x, y + 1.0 / k]],
            ));
            if i + j < K - 1 {
                out.push((
                    cell_index(i, j, true),
                    [
                        [x + 1.0 / k, y],
                        [x + 1.0 / k, y + 1.0 / k],
                        [x, y + 1.0 / k],
                    ],
                ));
            }
        }
    }
    out
}

fn tri() -> [Vec3; 3] {
    [
        Vec3::new(0.3, -0.2, 1.0),
        Vec3::new(2.0, 0.1, 0.5),
        Vec3::new(-0.4, 1.7, 0.8),
    ]
}

#[test]
fn uniform_triangle_matches_its_pdf() {
    let p = tri();
    let area = 0.5 * (p[1] - p[0]).cross(p[2] - p[0]).length() as f64;
    let mut counts = vec![0u64; 2 * K * K];
    for k in 0..N {
        let x = uniform_triangle(uniform2(4, k), &p);
        let [b1, b2] = triangle_barycentric(x, &p);
        // (c) in the domain: in the triangle's plane, inside its edges.
        let off_plane = (x - p[0]).dot((p[1] - p[0]).cross(p[2] - p[0]).normalize());
        assert!(off_plane.abs() < 1e-5, "sample {x} off the plane");
        assert!(uniform_triangle_pdf(x, &p) > 0.0, "sample {x} outside");
        counts[bary_bin(b1 as f64, b2 as f64)] += 1;
    }
    // Expected: N · ∫_bin pdf dA = N · (A / K²) · (1 / A) by the exact integral of a constant.
    let mut expected = vec![0.0; 2 * K * K];
    for (c, _) in bary_cells() {
        expected[c] = N as f64 / (K * K) as f64;
    }
    chi2_test("uniform triangle", &counts, &expected);

    // (b) ∫ pdf dA over a box around the triangle by the midpoint rule on its plane.
    let (e1, e2) = (p[1] - p[0], p[2] - p[0]);
    let m = 600;
    let mut s = 0.0;
    for a in 0..m {
        for b in 0..m {
            let (s1, s2) = ((a as f32 + 0.5) / m as f32, (b as f32 + 0.5) / m as f32);
            // The parallelogram p0 + s1 e1 + s2 e2 holds the triangle; its cells are A·2/m².
            s += uniform_triangle_pdf(p[0] + e1 * s1 + e2 * s2, &p) as f64;
        }
    }
    let total = s * 2.0 * area / (m * m) as f64;
    assert!((total - 1.0).abs() < 5e-3, "∫ pdf dA = {total}");
}

/// Solid angle of the spherical triangle of (not necessarily unit) `a`, `b`, `c` in f64 (Van
/// Oosterom & Strackee), independent of the code under test.
fn solid_angle_f64(a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> f64 {
    let n = |v: [f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    let dot = |u: [f64; 3], v: [f64; 3]| u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
    let cross = |u: [f64; 3], v: [f64; 3]| {
        [
            u[1] * v[2] - u[2] * v[1],
            u[2] * v[0] - u[0] * v[2],
            u[0] * v[1] - u[1] * v[0],
        ]
    };
    let (la, lb, lc) = (n(a), n(b), n(c));
    let num = dot(a, cross(b, c)).abs();
    let den = la * lb * lc + dot(a, b) * lc + dot(b, c) * la + dot(c, a) * lb;
    2.0 * num.atan2(den)
}

fn spherical_case(name: &str, p: [Vec3; 3], seed: u32) {
    let [a, b, c] = p.map(|v| v.normalize());
    let omega = spherical_triangle_solid_angle(a, b, c) as f64;
    let f64v = |v: Vec3| [v.x as f64, v.y as f64, v.z as f64];
    let exact = solid_angle_f64(f64v(p[0]), f64v(p[1]), f64v(p[2]));
    assert!(
        (omega - exact).abs() < 1e-5 * exact.max(1.0),
        "{name}: Ω = {omega}, exact {exact}"
    );
    let mut counts = vec![0u64; 2 * K * K];
    for k in 0..N {
        let (d, w) = spherical_triangle(uniform2(seed, k), a, b, c).expect("non-degenerate");
        assert_eq!(w as f64, omega);
        // (c) in the domain: a unit vector inside the triangle's three great circles.
        assert!((d.length() - 1.0).abs() < 1e-5, "{name}: |{d}| ≠ 1");
        assert!(
            spherical_triangle_pdf(d, a, b, c) > 0.0,
            "{name}: sample {d} outside"
        );
        // The bin: where the direction's ray meets the planar triangle p.
        let n = (p[1] - p[0]).cross(p[2] - p[0]);
        let x = d * (n.dot(p[0]) / n.dot(d));
        let [b1, b2] = triangle_barycentric(x, &p);
        counts[bary_bin(b1 as f64, b2 as f64)] += 1;
    }
    let mut expected = vec![0.0; 2 * K * K];
    let point = |q: [f64; 2]| {
        let v = p[0].as_dvec3() + (p[1] - p[0]).as_dvec3() * q[0] + (p[2] - p[0]).as_dvec3() * q[1];
        [v.x, v.y, v.z]
    };
    for (cell, [q0, q1, q2]) in bary_cells() {
        expected[cell] = N as f64 * solid_angle_f64(point(q0), point(q1), point(q2)) / exact;
    }
    chi2_test(name, &counts, &expected);

    // (b) ∫ pdf dω over the sphere, midpoint rule in (z, φ); the indicator's edge error is
    // O(1/grid).
    let total = sphere_integral(&|d| spherical_triangle_pdf(d, a, b, c), 1500, 1500);
    assert!((total - 1.0).abs() < 1e-2, "{name}: ∫ pdf dω = {total}");
}

#[test]
fn spherical_triangle_matches_its_pdf() {
    // Large, counter-clockwise as seen from the origin.
    spherical_case("large spherical triangle", tri(), 5);
    // Small and far, clockwise: the Cornell light's size seen from across the box.
    spherical_case(
        "small spherical triangle",
        [
            Vec3::new(0.0, 5.0, 1.0),
            Vec3::new(0.0, 5.0, 2.0),
            Vec3::new(1.3, 5.0, 1.0),
        ],
        6,
    );
}

#[test]
fn degenerate_spherical_triangle_gives_no_sample() {
    let a = Vec3::X;
    assert!(spherical_triangle([0.5, 0.5], a, a, Vec3::Y).is_none());
    let b = Vec3::new(1.0, 1.0, 0.0).normalize();
    assert!(spherical_triangle([0.5, 0.5], a, b, Vec3::Y).is_none());
}

// ---------------------------------------------------------------------------------------------
// The WGSL twin computes what the Rust twin computes
// ---------------------------------------------------------------------------------------------

const TWIN_KERNEL: &str = r#"
#import pathlab::warp::{warp_uniform_hemisphere, warp_cosine_hemisphere, warp_uniform_triangle, warp_spherical_triangle}
@group(0) @binding(0) var<storage, read> us: array<vec2<f32>>;
@group(0) @binding(1) var<storage, read_write> out: array<vec4<f32>>;

@compute @workgroup_size(64)
fn twin_main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if i >= arrayLength(&us) {
        return;
    }
    let u = us[i];
    out[5u * i] = vec4<f32>(warp_uniform_hemisphere(u), 0.0);
    out[5u * i + 1u] = vec4<f32>(warp_cosine_hemisphere(u), 0.0);
    out[5u * i + 2u] = vec4<f32>(warp_uniform_triangle(u, vec3<f32>(0.3, -0.2, 1.0),
        vec3<f32>(1.7, 0.3, -0.5), vec3<f32>(-0.7, 1.9, -0.2)), 0.0);
    out[5u * i + 3u] = warp_spherical_triangle(u, normalize(vec3<f32>(0.3, -0.2, 1.0)),
        normalize(vec3<f32>(2.0, 0.1, 0.5)), normalize(vec3<f32>(-0.4, 1.7, 0.8)));
    out[5u * i + 4u] = warp_spherical_triangle(u, normalize(vec3<f32>(0.0, 5.0, 1.0)),
        normalize(vec3<f32>(0.0, 5.0, 2.0)), normalize(vec3<f32>(1.3, 5.0, 1.0)));
}
"#;

#[test]
fn wgsl_twin_matches_rust_twin() {
    let ctx = common::ctx();
    // A 33 × 33 grid of the unit square, both ends included (1.0 is outside the samplers'
    // range but inside the warps' domain).
    let g = 33;
    let us: Vec<[f32; 2]> = (0..g * g)
        .map(|k| {
            [
                (k / g) as f32 / (g - 1) as f32,
                (k % g) as f32 / (g - 1) as f32,
            ]
        })
        .collect();
    let kernel = pathlab::shader::Composition::inline("warp twin", TWIN_KERNEL)
        .compose()
        .unwrap();
    let pipeline = compute_pipeline(ctx, "warp twin", &kernel, "twin_main").unwrap();
    let in_buf = storage_buffer(
        ctx,
        "warp inputs",
        bytemuck::cast_slice(&us),
        wgpu::BufferUsages::empty(),
    )
    .unwrap();
    let words = us.len() * 5;
    let out_buf = storage_buffer_zeroed(
        ctx,
        "warp outputs",
        (words * 16) as u64,
        wgpu::BufferUsages::COPY_SRC,
    )
    .unwrap();
    run_once(
        ctx,
        &pipeline,
        0,
        &[(0, &in_buf), (1, &out_buf)],
        [us.len().div_ceil(64) as u32, 1, 1],
    )
    .unwrap();
    let gpu: Vec<[f32; 4]> = read_pod(ctx, &out_buf, words).unwrap();

    let t = tri();
    let t2 = [
        t[0],
        t[0] + Vec3::new(1.7, 0.3, -0.5),
        t[0] + Vec3::new(-0.7, 1.9, -0.2),
    ];
    let small = [
        Vec3::new(0.0, 5.0, 1.0),
        Vec3::new(0.0, 5.0, 2.0),
        Vec3::new(1.3, 5.0, 1.0),
    ];
    let sph = |u: [f32; 2], p: [Vec3; 3]| {
        let [a, b, c] = p.map(|v| v.normalize());
        let (d, w) = spherical_triangle(u, a, b, c).unwrap();
        [d.x, d.y, d.z, w]
    };
    let v4 = |v: Vec3| [v.x, v.y, v.z, 0.0];
    let mut worst = [0.0f32; 5];
    for (k, &u) in us.iter().enumerate() {
        let want = [
            v4(uniform_hemisphere(u)),
            v4(cosine_hemisphere(u)),
            v4(uniform_triangle(u, &t2)),
            sph(u, t),
            sph(u, small),
        ];
        for w in 0..5 {
            for c in 0..4 {
                worst[w] = worst[w].max((want[w][c] - gpu[5 * k + w][c]).abs());
            }
        }
    }
    println!(
        "largest |WGSL − Rust| per warp (hemisphere, cosine, triangle, spherical ×2): {worst:?}"
    );
    for (w, name) in [
        "uniform hemisphere",
        "cosine hemisphere",
        "uniform triangle",
        "large spherical triangle",
        "small spherical triangle",
    ]
    .iter()
    .enumerate()
    {
        // Outputs are of size ~1: the two sides differ by the GPU's transcendental functions
        // (a few ulps). The spherical warp's atan2 and its sqrt(1 − q²), sqrt(1 − z²) near the
        // triangle's corners amplify that to a few 1e-6 (measured: 2.9e-6 and 4.9e-6).
        let tol = if w < 3 { 1e-6 } else { 1e-5 };
        assert!(
            worst[w] < tol,
            "{name}: WGSL and Rust differ by {}",
            worst[w]
        );
    }
}
