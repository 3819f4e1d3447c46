//! KHR_lights_punctual lights (src/light/punctual.rs, shaders/light/punctual.wgsl) over a
//! diffuse plane seen from above, pixel by pixel against their closed forms: a point light's
//! I cos θ / r² (integrated exactly over each pixel's footprint as a solid angle), a spot's cone
//! edges and a range window (by quadrature over each pixel), a directional light's E cos θ; and a
//! scene with punctual and area lights together. Every path is light → plane → camera (depth 2,
//! the plane is flat and alone), so the only noise is the pixel jitter: each pixel is checked
//! within 5 of its standard errors plus the quadrature's error, stated per test. 5σ, not 4σ:
//! 1024 pixels per image are tested together, and at 4σ the chance that one of them fails by
//! chance alone is about 6% (t with 63 degrees of freedom); at 5σ it is under 1%.

mod common;

use glam::Vec3;
use pathlab::integrator::Estimator;
use pathlab::scene::builtin::{plane_under_rect_light, RectLightSetup};
use pathlab::scene::{PunctualKind, PunctualLight, Scene};
use pathlab::stats::PixelStats;
use std::f64::consts::PI;

const ALBEDO: f64 = 0.5;
const SIZE: u32 = 32;

fn light(kind: PunctualKind, intensity: f32, position: Vec3, direction: Vec3) -> PunctualLight {
    PunctualLight {
        name: None,
        kind,
        intensity: Vec3::splat(intensity),
        position,
        direction: direction.normalize(),
        range: None,
    }
}

fn render(scene: Scene, spp: u64, seed: u32) -> PixelStats {
    let p = common::prepare(scene);
    common::render(
        p,
        &common::settings(SIZE, 2, seed),
        Estimator::default(),
        spp,
    )
}

/// The plane square of pixel (i, j) as x and z ranges; which image axis is which plane axis (and
/// their signs) does not matter for the lights here, which are symmetric in x, z and x ↔ z, or
/// constant over the plane.
fn footprint(i: u32, j: u32) -> ([f64; 2], [f64; 2]) {
    let h = 1.0 / SIZE as f64;
    let x0 = -0.5 + i as f64 * h;
    let z0 = -0.5 + j as f64 * h;
    ([x0, x0 + h], [z0, z0 + h])
}

/// Solid angle of the rectangle [0, a] × [0, b] at distance `h` below a point over its corner.
fn corner_solid_angle(a: f64, b: f64, h: f64) -> f64 {
    (a * b / (h * (a * a + b * b + h * h).sqrt())).atan()
}

/// Solid angle of [x0, x1] × [z0, z1] seen from a point at height `h` over the origin, by
/// inclusion–exclusion of corner rectangles (signed coordinates).
fn solid_angle(x: [f64; 2], z: [f64; 2], h: f64) -> f64 {
    let s = |a: f64, b: f64| a.signum() * b.signum() * corner_solid_angle(a.abs(), b.abs(), h);
    s(x[1], z[1]) - s(x[0], z[1]) - s(x[1], z[0]) + s(x[0], z[0])
}

/// Checks every pixel's red mean against `expected(i, j)` within 5 standard errors plus `tol`.
fn check_pixels(name: &str, stats: &PixelStats, tol: f64, expected: impl Fn(u32, u32) -> f64) {
    let mut worst = 0.0f64;
    for j in 0..SIZE {
        for i in 0..SIZE {
            let k = (j * SIZE + i) as usize;
            let got = stats.mean[k][0] as f64;
            let se = stats.std_error[k][0] as f64;
            let want = expected(i, j);
            let err = (got - want).abs();
            assert!(
                err <= 5.0 * se + tol,
                "{name}: pixel ({i}, {j}) is {got}, expected {want} (standard error {se}, \
                 tolerance {tol})"
            );
            worst = worst.max(err / want.abs().max(1e-12));
        }
    }
    eprintln!("{name}: worst relative error {worst:.2e}");
}

#[test]
fn point_light_gives_i_cos_over_r_squared() {
    let (intensity, h) = (2.0f32, 1.0f64);
    let mut scene = common::bare_plane();
    scene.punctual_lights.push(light(
        PunctualKind::Point,
        intensity,
        Vec3::new(0.0, h as f32, 0.0),
        Vec3::NEG_Y,
    ));
    let stats = render(scene, 64, 1);
    // Pixel mean = ρ/π · I · (1/A) ∫ cos θ / r² dA = ρ I Ω / (π A), Ω the footprint's solid angle.
    let area = (1.0 / SIZE as f64).powi(2);
    check_pixels("point", &stats, 1e-5, |i, j| {
        let (x, z) = footprint(i, j);
        ALBEDO * intensity as f64 * solid_angle(x, z, h) / (PI * area)
    });
}

/// ρ/π · I · mean over the pixel of cos θ / r² · f(point), by a 16 × 16 midpoint rule, for a
/// light at height `h` over the origin (f: the falloff at a plane point (x, z)).
fn quadrature(i: u32, j: u32, h: f64, intensity: f64, f: &dyn Fn(f64, f64) -> f64) -> f64 {
    let (x, z) = footprint(i, j);
    let n = 16;
    let mut sum = 0.0;
    for a in 0..n {
        for b in 0..n {
            let px = x[0] + (x[1] - x[0]) * (a as f64 + 0.5) / n as f64;
            let pz = z[0] + (z[1] - z[0]) * (b as f64 + 0.5) / n as f64;
            let r2 = px * px + pz * pz + h * h;
            sum += h / r2.powf(1.5) * f(px, pz);
        }
    }
    ALBEDO / PI * intensity * sum / (n * n) as f64
}

#[test]
fn spot_light_cone_edges_fall_off_as_the_extension_says() {
    let (intensity, h) = (3.0f32, 1.0f64);
    let (inner, outer) = (10f32.to_radians(), 20f32.to_radians());
    let mut scene = common::bare_plane();
    scene.punctual_lights.push(light(
        PunctualKind::Spot {
            inner_cone_angle: inner,
            outer_cone_angle: outer,
        },
        intensity,
        Vec3::new(0.0, h as f32, 0.0),
        Vec3::NEG_Y,
    ));
    let stats = render(scene, 64, 2);
    let scale = 1.0 / (inner.cos() as f64 - outer.cos() as f64).max(0.001);
    let offset = -(outer.cos() as f64) * scale;
    let falloff = |x: f64, z: f64| {
        let cd = h / (x * x + z * z + h * h).sqrt();
        (cd * scale + offset).clamp(0.0, 1.0).powi(2)
    };
    // Inside the inner cone (radius h tan 10° = 0.176) full, outside the outer one (0.364)
    // black: the image holds both edges. The midpoint rule's error is largest on the edges,
    // where the falloff's slope jumps: 2e-3 absolute of a peak of 0.48.
    check_pixels("spot", &stats, 2e-3, |i, j| {
        quadrature(i, j, h, intensity as f64, &falloff)
    });
    let corner = stats.mean[0][0];
    let centre = stats.mean[(16 * SIZE + 16) as usize][0];
    assert_eq!(corner, 0.0, "outside the outer cone is black");
    assert!(centre > 0.4, "inside the inner cone: {centre}");
}

#[test]
fn range_window_ends_a_point_light_smoothly() {
    let (intensity, h, range) = (2.0f64, 1.0f64, 1.15f64);
    let mut scene = common::bare_plane();
    scene.punctual_lights.push(PunctualLight {
        range: Some(range as f32),
        ..light(
            PunctualKind::Point,
            intensity as f32,
            Vec3::new(0.0, h as f32, 0.0),
            Vec3::NEG_Y,
        )
    });
    let stats = render(scene, 64, 3);
    let window = |x: f64, z: f64| {
        let d2 = x * x + z * z + h * h;
        (1.0 - (d2 * d2) / range.powi(4)).clamp(0.0, 1.0).powi(2)
    };
    check_pixels("range", &stats, 5e-4, |i, j| {
        quadrature(i, j, h, intensity, &window)
    });
    // The image's corners (distance 1.22) lie beyond the range.
    assert_eq!(stats.mean[0][0], 0.0);
}

#[test]
fn directional_light_gives_e_cos_theta() {
    let e = 4.0f32;
    let dir = Vec3::new(0.6, -0.8, 0.0);
    let mut scene = common::bare_plane();
    scene
        .punctual_lights
        .push(light(PunctualKind::Directional, e, Vec3::ZERO, dir));
    let stats = render(scene, 16, 4);
    let want = ALBEDO * e as f64 * 0.8 / PI;
    for (k, m) in stats.mean.iter().enumerate() {
        assert!(
            ((m[0] as f64) - want).abs() <= 1e-5 * want,
            "pixel {k}: {} instead of ρ E cos θ / π = {want}",
            m[0]
        );
    }
    // A light shining from below lights nothing on the upper face.
    let mut scene = common::bare_plane();
    scene
        .punctual_lights
        .push(light(PunctualKind::Directional, e, Vec3::ZERO, Vec3::Y));
    let stats = render(scene, 4, 5);
    assert!(stats.mean.iter().all(|m| m[0] == 0.0));
}

#[test]
fn punctual_and_area_lights_add_up() {
    // The plane under its rectangular light (radiance 10 at height 1, 1 × 1) plus a directional
    // light from the side (not blocked by the light's quad at the pixels' footprints seen from
    // there): E[both] = E[area alone] + E[directional alone, with the quad as an occluder].
    let setup = RectLightSetup::default();
    let dir = Vec3::new(0.9, -0.3, 0.2).normalize();
    let with_quad = plane_under_rect_light(&setup);
    let mut both = with_quad.clone();
    both.punctual_lights
        .push(light(PunctualKind::Directional, 2.0, Vec3::ZERO, dir));
    let mut dark = with_quad.clone();
    dark.materials[1].emission = Vec3::ZERO;
    dark.collect_area_lights();
    dark.punctual_lights = both.punctual_lights.clone();
    let b = render(both, 64, 6);
    let a = render(with_quad, 64, 7);
    let d = render(dark, 64, 8);
    let ((mb, sb), (ma, sa), (md, sd)) = (b.image_mean(0), a.image_mean(0), d.image_mean(0));
    let se = (sb * sb + sa * sa + sd * sd).sqrt();
    assert!(
        (mb - (ma + md)).abs() <= 4.0 * se,
        "together {mb} ± {sb}; apart {ma} ± {sa} + {md} ± {sd}"
    );
}
