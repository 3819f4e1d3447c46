//! The metallic-roughness BSDF inside the path kernel (tests/bsdf.rs tests the BSDF's WGSL
//! functions on their own): what the renderer computes with it equals what the BSDF's Rust twin
//! integrates in f64 on the CPU.
//!
//! Every scene here is a large flat quad (y = 0, front +Y) seen through a camera of 0.1° field of
//! view from ten units away, so every pixel sees nearly the same point x under the same view
//! direction; the pixels sit symmetrically about the centre, so the first-order change of the
//! value across the image averages out of the image mean, and what is left (second order, about
//! (0.009 units)² × curvature) is far below the tolerances. The expected value is the integral
//! at the centre; the tolerance is 4 standard errors of the image mean (a family of 20 checks
//! at 4σ: a chance failure has probability about 20 × 6.3·10⁻⁵ ≈ 1.3·10⁻³) plus a stated
//! allowance for the reference's own error (f32 evaluation, quadrature).
//!
//! - **White furnace**: the quad in a uniform white environment (radiance 1), depth 2 (camera →
//!   quad → sky; a flat quad never sees itself), so the pixel is the directional albedo A(μo) =
//!   ∫ f cos dωi, computed by the twin's quadrature (`BsdfKind::albedo`, 2048 nodes per side,
//!   within 10⁻⁵ of the exact value). Diffuse white (Lambert: exactly 1), white metal at
//!   roughness 0.05, 0.5 and 1 (≈ 1: Kulla–Conty compensation; without it a rough white metal
//!   reflects 0.31 head-on, see src/bsdf/metal_rough.rs), white dielectric at roughness 0.5, each
//!   at μo = 1, 0.5 and 0.1.
//! - **Area light, MIS**: a square light above the quad, centred on the mirror direction of the
//!   view; depth 2, so the pixel is ∫_light f(wo, wi) cos θi Le cos θl / d² dA (2D midpoint
//!   rule on a 2048² grid of the light in f64). Glossy metal (BSDF sampling finds the highlight)
//!   and rough dielectric (light sampling does): both strategies and their weights must add up.
//! - **Point light**: f(wo, wi) cos θi · I / r², no noise but the footprint's.

mod common;

use glam::{DVec3, Vec3};
use pathlab::bsdf::{BsdfKind, BsdfParams};
use pathlab::integrator::Estimator;
use pathlab::light::Environment;
use pathlab::render::RenderSettings;
use pathlab::scene::{Camera, Material, PunctualKind, PunctualLight, Scene};
use pathlab::stats::PixelStats;

const SIZE: u32 = 16;
const DISTANCE: f32 = 10.0;
const FOV_DEGREES: f32 = 0.1;

/// The camera's view direction from the centre x = origin: in the xy-plane at μo from +Y.
fn view_dir(mu: f32) -> Vec3 {
    Vec3::new((1.0 - mu * mu).max(0.0).sqrt(), mu, 0.0)
}

fn quad_scene(
    name: &str,
    base: f32,
    metallic: f32,
    roughness: f32,
    bsdf: BsdfKind,
    mu: f32,
) -> Scene {
    let mut scene = Scene {
        name: name.into(),
        bsdf,
        ..Default::default()
    };
    scene.materials.push(Material {
        base_color: glam::Vec4::new(base, base, base, 1.0),
        metallic,
        roughness,
        ..Default::default()
    });
    let h = 50.0;
    scene.push_quad(
        Vec3::new(-h, 0.0, -h),
        Vec3::new(-h, 0.0, h),
        Vec3::new(h, 0.0, h),
        Vec3::new(h, 0.0, -h),
        0,
    );
    let wo = view_dir(mu);
    // Up: +Z is never parallel to the view direction here.
    scene.cameras.push(Camera::look_at(
        wo * DISTANCE,
        Vec3::ZERO,
        Vec3::Z,
        FOV_DEGREES.to_radians(),
    ));
    scene
}

fn render(scene: Scene, spp: u64, seed: u32) -> PixelStats {
    let p = common::prepare(scene);
    let s = RenderSettings {
        ..common::settings(SIZE, 2, seed)
    };
    common::render(p, &s, Estimator::default(), spp)
}

fn params(base: f32, metallic: f32, roughness: f32) -> BsdfParams {
    BsdfParams::new(Vec3::splat(base), metallic, roughness)
}

fn check(what: &str, stats: &PixelStats, want: f64, allowance: f64) {
    let (mean, se) = stats.image_mean(0);
    let tol = 4.0 * se + allowance;
    assert!(
        (mean - want).abs() <= tol,
        "{what}: image mean {mean:.6} ± {se:.2e}, expected {want:.6} (tolerance {tol:.2e})"
    );
    eprintln!("{what}: {mean:.6} ± {se:.1e}, expected {want:.6}");
}

#[test]
fn white_furnace_equals_the_twins_directional_albedo() {
    // (label, BSDF, base colour, metallic, roughness)
    let cases = [
        ("diffuse white", BsdfKind::Lambert, 1.0, 0.0, 1.0),
        (
            "white metal, roughness 0.05",
            BsdfKind::MetalRough,
            1.0,
            1.0,
            0.05,
        ),
        (
            "white metal, roughness 0.5",
            BsdfKind::MetalRough,
            1.0,
            1.0,
            0.5,
        ),
        (
            "white metal, roughness 1",
            BsdfKind::MetalRough,
            1.0,
            1.0,
            1.0,
        ),
        (
            "white dielectric, roughness 0.5",
            BsdfKind::MetalRough,
            1.0,
            0.0,
            0.5,
        ),
    ];
    let mut seed = 1;
    for (label, bsdf, base, metallic, roughness) in cases {
        for mu in [1.0f32, 0.5, 0.1] {
            let mut scene = quad_scene(label, base, metallic, roughness, bsdf, mu);
            scene.environment = Some(Environment::constant(Vec3::ONE));
            let stats = render(scene, 256, seed);
            seed += 1;
            // The local frame: normal +Z, wo in the xz-plane.
            let wo = Vec3::new((1.0 - mu * mu).max(0.0).sqrt(), 0.0, mu);
            let want = bsdf.albedo(&params(base, metallic, roughness), wo, 2048).x;
            if bsdf == BsdfKind::Lambert {
                assert!(
                    (want - 1.0).abs() < 1e-4,
                    "Lambert's albedo by quadrature: {want}"
                );
            }
            // Allowance: the quadrature (≤ 1e-5) and f32 sums.
            check(&format!("{label}, μo = {mu}"), &stats, want, 3e-5);
            if metallic == 1.0 {
                // Kulla–Conty: a white metal loses almost nothing (src/bsdf/metal_rough.rs).
                assert!(want > 0.98, "{label}, μo = {mu}: albedo {want}");
            }
        }
    }
}

/// ∫ over the light square (centre c, side `side`, facing −Y) of f cos θi Le cos θl / d² dA at
/// the origin, seen from `wo_world`, by the midpoint rule on an n × n grid.
fn area_light_reference(
    m: &BsdfParams,
    wo_world: Vec3,
    c: Vec3,
    side: f64,
    le: f64,
    n: usize,
) -> f64 {
    // World → local: normal +Y → +Z, x stays x, z → −y (a right-handed turn about x).
    let local = |v: DVec3| DVec3::new(v.x, -v.z, v.y);
    let wo = local(wo_world.as_dvec3()).as_vec3();
    let h = side / n as f64;
    let mut sum = 0.0;
    for i in 0..n {
        for j in 0..n {
            let y = c.as_dvec3()
                + DVec3::new(
                    -0.5 * side + (i as f64 + 0.5) * h,
                    0.0,
                    -0.5 * side + (j as f64 + 0.5) * h,
                );
            let d2 = y.length_squared();
            let wi = y / d2.sqrt();
            let cos_l = wi.y; // the light faces −Y: cos at the light is (−wi)·(−Y)
            if cos_l <= 0.0 {
                continue;
            }
            let f = BsdfKind::MetalRough.eval(m, wo, local(wi).as_vec3()).x as f64;
            sum += f * le * cos_l / d2 * h * h;
        }
    }
    sum
}

#[test]
fn area_light_through_mis_equals_quadrature_of_the_twin() {
    let mu = 0.6f32;
    let wo = view_dir(mu);
    // The mirror direction of the view, and a light square 2 units along it, horizontal.
    let mirror = Vec3::new(-wo.x, wo.y, 0.0);
    let centre = mirror * (2.0 / mirror.y);
    let (side, le) = (0.8f32, 5.0f32);
    let cases = [
        ("glossy metal (roughness 0.1)", 0.9, 1.0, 0.1),
        ("metal, roughness 0.5", 0.9, 1.0, 0.5),
        ("dielectric, roughness 0.3", 0.7, 0.0, 0.3),
    ];
    for (k, (label, base, metallic, roughness)) in cases.into_iter().enumerate() {
        let mut scene = quad_scene(label, base, metallic, roughness, BsdfKind::MetalRough, mu);
        scene.materials.push(Material {
            base_color: glam::Vec4::ZERO.with_w(1.0),
            metallic: 0.0,
            roughness: 1.0,
            emission: Vec3::splat(le),
            ..Default::default()
        });
        let s = 0.5 * side;
        // Counter-clockwise seen from below: the front faces −Y.
        scene.push_quad(
            centre + Vec3::new(-s, 0.0, -s),
            centre + Vec3::new(s, 0.0, -s),
            centre + Vec3::new(s, 0.0, s),
            centre + Vec3::new(-s, 0.0, s),
            1,
        );
        scene.collect_area_lights();
        assert_eq!(scene.area_lights.len(), 2, "the light's two triangles");
        let stats = render(scene, 1024, 40 + k as u32);
        let want = area_light_reference(
            &params(base, metallic, roughness),
            wo,
            centre,
            side as f64,
            le as f64,
            2048,
        );
        // Allowance: the midpoint rule (a smooth integrand, h = 4·10⁻⁴) and f32, 2·10⁻⁴ relative.
        check(label, &stats, want, 2e-4 * want);
    }
}

#[test]
fn point_light_gives_f_cos_i_over_r_squared() {
    let mu = 0.8f32;
    let wo = view_dir(mu);
    let light_pos = Vec3::new(-0.3, 1.5, 0.4);
    let intensity = 3.0f32;
    for (k, (label, base, metallic, roughness)) in [
        ("metal, roughness 0.5", 0.8, 1.0, 0.5),
        ("dielectric, roughness 0.4", 0.6, 0.0, 0.4),
    ]
    .into_iter()
    .enumerate()
    {
        let mut scene = quad_scene(label, base, metallic, roughness, BsdfKind::MetalRough, mu);
        scene.punctual_lights.push(PunctualLight {
            name: None,
            kind: PunctualKind::Point,
            intensity: Vec3::splat(intensity),
            position: light_pos,
            direction: Vec3::NEG_Y,
            range: None,
        });
        let stats = render(scene, 64, 60 + k as u32);
        let local = |v: Vec3| Vec3::new(v.x, -v.z, v.y);
        let r2 = light_pos.length_squared() as f64;
        let f_cos = BsdfKind::MetalRough
            .eval(
                &params(base, metallic, roughness),
                local(wo),
                local(light_pos.normalize()),
            )
            .x as f64;
        let want = f_cos * intensity as f64 / r2;
        check(label, &stats, want, 1e-4 * want);
    }
}
