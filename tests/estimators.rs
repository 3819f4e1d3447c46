//! The estimator laboratory: every integrator/strategy kernel validates; every direct-lighting
//! and irradiance strategy matches the closed form on the plane under a rectangular light; all
//! direct strategies agree on the Cornell box, with each other and with the path tracer at max
//! depth 2; the control variate is unbiased and reduces variance. On the Vulkan adapter
//! (lavapipe in CI).
//!
//! Every Monte Carlo assertion states its expected value and its tolerance in standard errors of
//! the image mean (4σ); seeds are fixed, so each run is reproducible.

mod common;

use common::settings;
use glam::{DVec3, Vec3};
use pathlab::integrator::{Estimator, Integrator, Strategy};
use pathlab::render::kernel::{kernel, KernelFeatures, KernelOptions};
use pathlab::render::{RenderSettings, Renderer};
use pathlab::sampler::SamplerKind;
use pathlab::scene::builtin::{self, RectLightSetup};
use pathlab::scene::Scene;
use pathlab::stats::PixelStats;

fn render(scene: &Scene, s: &RenderSettings, estimator: Estimator, spp: u64) -> PixelStats {
    common::render(common::prepare(scene.clone()), s, estimator, spp)
}

fn est(integrator: Integrator, strategy: Strategy) -> Estimator {
    Estimator::new(integrator, strategy).unwrap()
}

fn image_mean(stats: &PixelStats, c: usize) -> (f64, f64) {
    stats.image_mean(c)
}

/// Per-pixel variance of one luminance sample, averaged over the image.
fn mean_variance(stats: &PixelStats) -> f64 {
    stats
        .luminance_variance
        .iter()
        .map(|&v| v as f64)
        .sum::<f64>()
        / stats.luminance_variance.len() as f64
}

/// Per-pixel luminance variance averaged over the pixels where `keep` is true.
fn masked_variance(stats: &PixelStats, keep: &[bool]) -> f64 {
    let (sum, n) = stats
        .luminance_variance
        .iter()
        .zip(keep)
        .filter(|(_, &k)| k)
        .fold((0.0, 0usize), |(s, n), (&v, _)| (s + v as f64, n + 1));
    sum / n.max(1) as f64
}

/// The ratio of `a`'s to `b`'s mean per-pixel luminance variance over the pixels where `keep`
/// is true (all pixels: `None`), with its standard error as a ratio estimator over pixels:
/// SE(ā/b̄) ≈ sd_p(a_p − R b_p) / (b̄ √K). The two renders have independent seeds; the spread
/// over pixels also holds how the per-pixel ratio varies across the image, so this overstates
/// the sampling error (conservative bands).
fn variance_ratio(a: &PixelStats, b: &PixelStats, keep: Option<&[bool]>) -> (f64, f64) {
    let pairs: Vec<(f64, f64)> = a
        .luminance_variance
        .iter()
        .zip(&b.luminance_variance)
        .enumerate()
        .filter(|(i, _)| keep.is_none_or(|k| k[*i]))
        .map(|(_, (&x, &y))| (x as f64, y as f64))
        .collect();
    let k = pairs.len() as f64;
    let (ma, mb) = (
        pairs.iter().map(|p| p.0).sum::<f64>() / k,
        pairs.iter().map(|p| p.1).sum::<f64>() / k,
    );
    let r = ma / mb;
    let d2 = pairs.iter().map(|&(x, y)| (x - r * y).powi(2)).sum::<f64>() / (k - 1.0);
    (r, d2.sqrt() / (mb * k.sqrt()))
}

/// Asserts that a variance ratio measured here is the README's `claimed` figure within 4 of its
/// standard errors (plus half a unit of the README's last digit, `rounding`).
fn assert_ratio(name: &str, (r, se): (f64, f64), claimed: f64, rounding: f64) {
    let z = ((r - claimed).abs() - rounding).max(0.0) / se;
    println!("{name}: variance ratio {r:.4} ± {se:.2e}, README {claimed}: {z:.2} σ");
    assert!(
        z < 4.0,
        "{name}: variance ratio {r:.4} ± {se:.2e} is {z:.2} σ from the README's {claimed}"
    );
}

/// Pixels away from the emitters seen directly: in direct lighting the camera jitter across a
/// light's edge gives every strategy the same large variance there (the light's radiance, 12.5
/// in luminance, against ≲ 1 for lit surfaces), which would swamp the comparison of how each
/// strategy samples the light *arriving* at a surface. Pixels with mean luminance above 2, and
/// their 8 neighbours, are left out.
fn away_from_emitters(stats: &PixelStats) -> Vec<bool> {
    let (w, h) = (stats.width as i64, stats.height as i64);
    let bright: Vec<bool> = stats.luminance_mean.iter().map(|&m| m > 2.0).collect();
    (0..w * h)
        .map(|i| {
            let (x, y) = (i % w, i / w);
            !(-1..=1).any(|dy| {
                (-1..=1).any(|dx| {
                    let (u, v) = (x + dx, y + dy);
                    u >= 0 && v >= 0 && u < w && v < h && bright[(v * w + u) as usize]
                })
            })
        })
        .collect()
}

// ---------------------------------------------------------------------------------------------
// Every kernel variant validates (naga, no GPU)
// ---------------------------------------------------------------------------------------------

fn compose(f: &KernelFeatures, e: &Estimator) -> pathlab::shader::Kernel {
    kernel(f, e, &KernelOptions::default()).unwrap_or_else(|err| panic!("{}: {err:#}", e.name()))
}

#[test]
fn every_estimator_kernel_validates() {
    let all = Estimator::all();
    assert_eq!(all.len(), 20);
    for e in &all {
        for &sampler in SamplerKind::ALL {
            for brute_force in [None, Some(4), Some(32)] {
                let f = KernelFeatures {
                    area_lights: true,
                    sampler,
                    brute_force,
                    env: Default::default(),
                    punctual: false,
                    bsdf: Default::default(),
                    textures: false,
                    attributes: None,
                    alpha: false,
                };
                if let Err(err) = compose(&f, e).validate() {
                    panic!("{} {}: {err:#}", f.name(), e.name());
                }
            }
        }
    }
}

#[test]
fn default_estimator_is_the_path_tracer_and_bad_choices_are_refused() {
    assert_eq!(Estimator::default().integrator, Integrator::Path);
    assert_eq!(Estimator::default().strategy, Strategy::MisPower);
    for area_lights in [false, true] {
        let f = KernelFeatures {
            area_lights,
            ..KernelFeatures::ALL
        };
        let k = compose(&f, &Estimator::default());
        // The path tracer binds its own module and no strategy (it has one, built in).
        assert!(k.label.contains("integrator/path.wgsl"), "{}", k.label);
        assert!(!k.label.contains("integrator/strategy/"), "{}", k.label);
        assert!(!k.has_function("incident"));
    }
    let no_lights = KernelFeatures {
        area_lights: false,
        ..KernelFeatures::ALL
    };
    let e = kernel(
        &no_lights,
        &est(Integrator::Direct, Strategy::Cosine),
        &KernelOptions::default(),
    )
    .err()
    .unwrap()
    .to_string();
    assert!(e.contains("emissive"), "{e}");
    let bad = Estimator {
        integrator: Integrator::Path,
        strategy: Strategy::Uniform,
    };
    assert!(kernel(&KernelFeatures::ALL, &bad, &KernelOptions::default()).is_err());
}

/// Each strategy's kernel is composed from that strategy's own module (its registry entry's
/// WGSL file), and from no other strategy's.
#[test]
fn each_strategy_kernel_binds_its_own_module() {
    for &s in Strategy::ALL {
        let e = est(Integrator::Irradiance, s);
        let k = compose(&KernelFeatures::ALL, &e);
        assert!(k.label.contains(s.info().wgsl), "{}: {}", s, k.label);
        for &other in Strategy::ALL.iter().filter(|&&o| o != s) {
            assert!(!k.label.contains(&format!("{} ", other.info().wgsl)));
        }
        assert!(k.has_function("incident"));
        pathlab::shader::source(s.info().wgsl).unwrap();
    }
}

#[test]
fn renderer_refuses_nonsense_and_too_many_lights_for_cv() {
    let scene = builtin::plane_under_rect_light(&RectLightSetup::default());
    let cam = scene.camera(None).unwrap();
    let bad = Estimator {
        integrator: Integrator::Direct,
        strategy: Strategy::Cv,
    };
    let e = Renderer::with_estimator(
        common::prepare(scene.clone()),
        &cam,
        &settings(8, 2, 0),
        bad,
    )
    .err()
    .expect("direct + cv must be refused");
    assert!(format!("{e}").contains("irradiance"), "{e}");
    // 80 emissive triangles: more than the control variate sums over.
    let sphere = builtin::furnace_sphere(0.5, 1.0, 1);
    assert_eq!(sphere.area_lights.len(), 80);
    let cam = sphere.camera(None).unwrap();
    let cv = est(Integrator::Irradiance, Strategy::Cv);
    let e = Renderer::with_estimator(
        common::prepare(sphere.clone()),
        &cam,
        &settings(8, 2, 0),
        cv,
    )
    .err()
    .expect("cv over 80 light triangles must be refused");
    assert!(format!("{e}").contains("at most 64"), "{e}");
}

// ---------------------------------------------------------------------------------------------
// The plane under a rectangular light: closed form per pixel
// ---------------------------------------------------------------------------------------------

const PLANE_SIZE: u32 = 24;
const PLANE_SPP: u64 = 192;

/// The exact expected irradiance of every pixel: E (Lambert's formula) averaged over the pixel's
/// footprint on the plane, through the camera model of shaders/render/camera.wgsl (6 × 6
/// midpoints per pixel). The kernels shade at the hit point moved off the plane by
/// `offset_ray`'s 3·10⁻⁵ × scene size (6·10⁻⁴ here, which alone changes E by ~10⁻³), so
/// the closed form is taken at that height.
fn plane_expected_irradiance(setup: &RectLightSetup, scene: &Scene) -> Vec<f64> {
    let cam = scene.camera(None).unwrap();
    let (eye, fwd, right, up) = (
        cam.position.as_dvec3(),
        cam.forward.as_dvec3(),
        cam.right().as_dvec3(),
        cam.up.as_dvec3(),
    );
    let tan = (0.5 * cam.yfov as f64).tan();
    let lift = 3.0e-5 * scene.bounds().extent().max_element() as f64;
    let n = PLANE_SIZE as usize;
    let sub = 6;
    let mut out = Vec::with_capacity(n * n);
    for py in 0..n {
        for px in 0..n {
            let mut e = 0.0;
            for a in 0..sub {
                for b in 0..sub {
                    let jx = (a as f64 + 0.5) / sub as f64;
                    let jy = (b as f64 + 0.5) / sub as f64;
                    let ndc_x = (px as f64 + jx) / n as f64 * 2.0 - 1.0;
                    let ndc_y = (py as f64 + jy) / n as f64 * 2.0 - 1.0;
                    let d: DVec3 = (fwd + right * (ndc_x * tan) + up * (-ndc_y * tan)).normalize();
                    let t = -eye.y / d.y;
                    let p = eye + d * t;
                    let x = Vec3::new(p.x as f32, lift as f32, p.z as f32);
                    e += builtin::rect_light_irradiance(setup, x) as f64;
                }
            }
            out.push(e / (sub * sub) as f64);
        }
    }
    out
}

/// Image mean of (estimate − exact) within 4 standard errors, every channel. A relative
/// allowance of 10⁻⁴ of the exact mean covers f32 rounding, which is all that is left for an
/// estimator of (near) zero variance (the control variate with nothing to occlude).
fn assert_matches(name: &str, stats: &PixelStats, exact: &[f64]) -> f64 {
    let p = exact.len() as f64;
    let want = exact.iter().sum::<f64>() / p;
    let mut worst = 0.0f64;
    for c in 0..4 {
        let (mean, se) = image_mean(stats, c);
        let tol = 4.0 * se + 1e-4 * want;
        let z = (mean - want) / se.max(1e-30);
        assert!(
            (mean - want).abs() <= tol,
            "{name}, channel {c}: image mean {mean:.6}, exact {want:.6}, standard error {se:.2e} \
             ({z:.2} standard errors off)"
        );
        worst = worst.max(z.abs());
    }
    // A spatial check as well: a wrong pixel-to-plane mapping or a wrong falloff with distance
    // could keep the image mean. The left and right halves must each match (4σ).
    let n = PLANE_SIZE as usize;
    for half in 0..2 {
        let idx: Vec<usize> = (0..n * n)
            .filter(|i| (i % n < n / 2) == (half == 0))
            .collect();
        let m = idx.len() as f64;
        let mean = idx
            .iter()
            .map(|&i| stats.luminance_mean[i] as f64)
            .sum::<f64>()
            / m;
        let want = idx.iter().map(|&i| exact[i]).sum::<f64>() / m;
        let var: f64 = idx
            .iter()
            .map(|&i| stats.luminance_variance[i] as f64)
            .sum();
        let se = (var / stats.n as f64).sqrt() / m;
        assert!(
            (mean - want).abs() <= 4.0 * se + 1e-4 * want,
            "{name}, half {half}: mean {mean:.6}, exact {want:.6}, standard error {se:.2e}"
        );
    }
    worst
}

#[test]
fn every_irradiance_strategy_matches_lamberts_formula_on_the_plane() {
    let setup = RectLightSetup::default();
    let scene = builtin::plane_under_rect_light(&setup);
    let exact = plane_expected_irradiance(&setup, &scene);
    // light-centre is biased by design: its own test is below.
    for (i, &s) in Strategy::ALL
        .iter()
        .enumerate()
        .filter(|(_, s)| !s.biased())
    {
        let e = est(Integrator::Irradiance, s);
        let stats = render(
            &scene,
            &settings(PLANE_SIZE, 2, 40 + i as u32),
            e,
            PLANE_SPP,
        );
        let z = assert_matches(&e.name(), &stats, &exact);
        println!(
            "plane {}: worst |z| {z:.2}, mean per-pixel variance {:.4e}",
            e.name(),
            mean_variance(&stats)
        );
    }
}

#[test]
fn every_direct_strategy_matches_albedo_e_over_pi_on_the_plane() {
    let setup = RectLightSetup::default();
    let scene = builtin::plane_under_rect_light(&setup);
    let k = setup.albedo as f64 / std::f64::consts::PI;
    let exact: Vec<f64> = plane_expected_irradiance(&setup, &scene)
        .iter()
        .map(|e| k * e)
        .collect();
    for (i, &s) in Strategy::ALL
        .iter()
        .enumerate()
        .filter(|(_, s)| !s.biased())
    {
        let Ok(e) = Estimator::new(Integrator::Direct, s) else {
            continue;
        };
        let stats = render(
            &scene,
            &settings(PLANE_SIZE, 2, 60 + i as u32),
            e,
            PLANE_SPP,
        );
        let z = assert_matches(&e.name(), &stats, &exact);
        println!("plane {}: worst |z| {z:.2}", e.name());
    }
}

/// light-centre replaces the light by a point at its centre: with the grid sampler at 1 spp the
/// camera ray goes through the pixel centre, so every pixel must equal the point-light value
/// E = L_e A cos θ_x cos θ_y / d² at the shading point, exactly (to f32 rounding: 2·10⁻⁴
/// relative), and a second render with another seed must be bit for bit the same. The bias
/// against Lambert's formula is then stated, not hidden: more than 1% of the image mean here.
#[test]
fn light_centre_is_the_point_light_value_at_the_light_centre() {
    let setup = RectLightSetup::default();
    let scene = builtin::plane_under_rect_light(&setup);
    let e = est(Integrator::Irradiance, Strategy::LightCentre);
    let grid = |seed| RenderSettings {
        sampler: SamplerKind::Grid,
        ..settings(PLANE_SIZE, 2, seed)
    };
    let a = render(&scene, &grid(1), e, 1);
    let b = render(&scene, &grid(2), e, 1);
    assert_eq!(
        a.mean, b.mean,
        "light-centre with the grid sampler is deterministic"
    );

    let cam = scene.camera(None).unwrap();
    let (eye, fwd, right, up) = (
        cam.position.as_dvec3(),
        cam.forward.as_dvec3(),
        cam.right().as_dvec3(),
        cam.up.as_dvec3(),
    );
    let tan = (0.5 * cam.yfov as f64).tan();
    let lift = 3.0e-5 * scene.bounds().extent().max_element() as f64;
    let centre = setup.light_center.as_dvec3();
    let area = (setup.light_size.x * setup.light_size.y) as f64;
    let n = PLANE_SIZE as usize;
    let (mut worst, mut sum_point, mut sum_area) = (0.0f64, 0.0, 0.0);
    for py in 0..n {
        for px in 0..n {
            let ndc_x = (px as f64 + 0.5) / n as f64 * 2.0 - 1.0;
            let ndc_y = (py as f64 + 0.5) / n as f64 * 2.0 - 1.0;
            let d: DVec3 = (fwd + right * (ndc_x * tan) + up * (-ndc_y * tan)).normalize();
            let p = eye + d * (-eye.y / d.y);
            let x = DVec3::new(p.x, lift, p.z);
            let to = centre - x;
            let d2 = to.length_squared();
            let cos = to.y / d2.sqrt(); // the same at x (normal +Y) and at the light (−Y)
            let want = setup.radiance as f64 * area * cos * cos / d2;
            let got = a.luminance_mean[py * n + px] as f64;
            worst = worst.max((got - want).abs() / want);
            sum_point += want;
            sum_area +=
                builtin::rect_light_irradiance(&setup, Vec3::new(p.x as f32, 0.0, p.z as f32))
                    as f64;
        }
    }
    println!(
        "light-centre: worst relative difference from the point-light formula {worst:.2e};          image mean {:.4} against Lambert's {:.4}",
        sum_point / (n * n) as f64,
        sum_area / (n * n) as f64
    );
    assert!(
        worst < 2e-4,
        "light-centre differs from the point light by {worst:.2e}"
    );
    assert!(
        (sum_point - sum_area).abs() > 0.01 * sum_area,
        "the point-light approximation of a 1 × 1 light at height 1 must be visibly biased"
    );
}

#[test]
fn rectangle_strategies_and_the_grid_sampler_refuse_what_they_cannot_do() {
    // 80 light triangles: no single parallelogram.
    let sphere = builtin::furnace_sphere(0.5, 1.0, 1);
    let cam = sphere.camera(None).unwrap();
    for s in [Strategy::LightRect, Strategy::LightCentre] {
        let e = Renderer::with_estimator(
            common::prepare(sphere.clone()),
            &cam,
            &settings(8, 2, 0),
            est(Integrator::Direct, s),
        )
        .err()
        .expect("a rectangle strategy needs one rectangular light");
        assert!(format!("{e}").contains("exactly two"), "{e}");
    }
    // The built-in scenes with a quad light are accepted, with the right rectangle.
    let setup = RectLightSetup::default();
    let r = builtin::plane_under_rect_light(&setup)
        .rect_light()
        .unwrap();
    assert_eq!(r.centre(), setup.light_center);
    assert!((r.area - 1.0).abs() < 1e-6 && r.normal == Vec3::NEG_Y);
    builtin::cornell_box().rect_light().unwrap();
    builtin::soft_shadow().rect_light().unwrap();
    // The grid sampler with the path tracer.
    let scene = builtin::plane_under_rect_light(&setup);
    let cam = scene.camera(None).unwrap();
    let s = RenderSettings {
        sampler: SamplerKind::Grid,
        ..settings(8, 2, 0)
    };
    let e = Renderer::with_estimator(
        common::prepare(scene.clone()),
        &cam,
        &s,
        Estimator::default(),
    )
    .err()
    .expect("grid + path must be refused");
    assert!(format!("{e}").contains("--integrator direct"), "{e}");
}

// ---------------------------------------------------------------------------------------------
// The Cornell box: agreement between strategies, with the path tracer, and variance
// ---------------------------------------------------------------------------------------------

const BOX_SIZE: u32 = 32;
const BOX_SPP: u64 = 128;

fn agree(a_name: &str, a: &PixelStats, b_name: &str, b: &PixelStats) {
    for c in 0..4 {
        let (ma, ea) = image_mean(a, c);
        let (mb, eb) = image_mean(b, c);
        let se = (ea * ea + eb * eb).sqrt();
        let z = (ma - mb) / se;
        assert!(
            z.abs() < 4.0,
            "channel {c}: {a_name} {ma:.5} ± {ea:.1e} and {b_name} {mb:.5} ± {eb:.1e} differ by \
             {z:.2} combined standard errors"
        );
    }
}

#[test]
fn direct_strategies_agree_on_the_cornell_box_and_with_the_path_tracer() {
    let scene = builtin::cornell_box();
    let mut results: Vec<(Estimator, PixelStats)> = Vec::new();
    for (i, &s) in Strategy::ALL
        .iter()
        .enumerate()
        .filter(|(_, s)| !s.biased())
    {
        let Ok(e) = Estimator::new(Integrator::Direct, s) else {
            continue;
        };
        results.push((
            e,
            render(&scene, &settings(BOX_SIZE, 2, 80 + i as u32), e, BOX_SPP),
        ));
    }
    for i in 0..results.len() {
        for j in i + 1..results.len() {
            agree(
                &results[i].0.name(),
                &results[i].1,
                &results[j].0.name(),
                &results[j].1,
            );
        }
    }
    let path = render(
        &scene,
        &settings(BOX_SIZE, 2, 99),
        Estimator::default(),
        BOX_SPP,
    );
    let mis = &results
        .iter()
        .find(|(e, _)| e.strategy == Strategy::MisPower)
        .unwrap()
        .1;
    agree("path at max depth 2", &path, "direct/mis-power", mis);
    let light = &results
        .iter()
        .find(|(e, _)| e.strategy == Strategy::LightArea)
        .unwrap()
        .1;
    agree("path at max depth 2", &path, "direct/light-area", light);

    // The variance table the report quotes: mean per-pixel variance relative to light-area,
    // over the whole image and away from the emitters seen directly.
    let keep = away_from_emitters(light);
    let kept = keep.iter().filter(|&&k| k).count();
    let v_light = mean_variance(light);
    let m_light = masked_variance(light, &keep);
    println!(
        "cornell: {kept} of {} pixels away from the emitters",
        keep.len()
    );
    for (name, st) in results
        .iter()
        .map(|(e, st)| (e.name(), st))
        .chain([("path (max depth 2)".to_string(), &path)])
    {
        println!(
            "cornell {name:<26} variance: whole image {:.4e} (ratio {:.3}), away from emitters \
             {:.4e} (ratio {:.3})",
            mean_variance(st),
            mean_variance(st) / v_light,
            masked_variance(st, &keep),
            masked_variance(st, &keep) / m_light
        );
    }
    // The README's table ("Estimators compared"): each ratio to light-area away from the
    // emitters, within 4 standard errors (see `variance_ratio`). Uniform hemisphere sampling
    // of a small light is far worse; sampling the light's solid angle beats its area (the 1/r²
    // and the cosine at the light are no longer left to chance).
    let by = |s: Strategy| &results.iter().find(|(e, _)| e.strategy == s).unwrap().1;
    let mask = Some(&keep[..]);
    for (s, claimed, rounding) in [
        (Strategy::Uniform, 897.0, 0.5),
        (Strategy::Cosine, 642.0, 0.5),
        (Strategy::Bsdf, 646.0, 0.5),
        (Strategy::LightSolidAngle, 0.82, 0.005),
        (Strategy::MisBalance, 1.05, 0.005),
        (Strategy::MisPower, 0.99, 0.005),
    ] {
        assert_ratio(
            &format!("direct/{s}"),
            variance_ratio(by(s), light, mask),
            claimed,
            rounding,
        );
    }
    assert_ratio(
        "path at max depth 2",
        variance_ratio(&path, light, mask),
        0.99,
        0.005,
    );
    let m_solid = masked_variance(by(Strategy::LightSolidAngle), &keep);
    assert!(
        m_solid < m_light,
        "light-solid-angle {m_solid:.3e} vs light-area {m_light:.3e}"
    );
}

// ---------------------------------------------------------------------------------------------
// The control variate: unbiased, and what it buys with and without occlusion
// ---------------------------------------------------------------------------------------------

fn cv_against_light_area(name: &str, scene: &Scene, size: u32, spp: u64) -> (f64, f64) {
    let la = est(Integrator::Irradiance, Strategy::LightArea);
    let cv = est(Integrator::Irradiance, Strategy::Cv);
    let a = render(scene, &settings(size, 2, 7), la, spp);
    let b = render(scene, &settings(size, 2, 8), cv, spp);
    agree(&format!("{name} light-area"), &a, &format!("{name} cv"), &b);
    let ratio = variance_ratio(&b, &a, None);
    println!(
        "{name}: irradiance variance light-area {:.4e}, cv {:.4e}, cv / light-area {:.4}",
        mean_variance(&a),
        mean_variance(&b),
        ratio.0
    );
    ratio
}

#[test]
fn control_variate_is_unbiased_and_reduces_variance() {
    let setup = RectLightSetup::default();
    let plane = builtin::plane_under_rect_light(&setup);
    // Nothing occludes the plane: E_visible = E_unoccluded, so the correction term is 0 and
    // all the variance left is E's variation across each pixel's footprint (the camera ray is
    // jittered over the pixel); measured 1.0e-3 of light-area's.
    // The README's figures, within 4 standard errors (see `variance_ratio`).
    let r_plane = cv_against_light_area("plane", &plane, PLANE_SIZE, 64);
    assert_ratio("plane cv / light-area", r_plane, 1.0e-3, 0.05e-3);
    // The boxes occlude the light from part of the floor and walls: the correction term is
    // non-zero there, so the control variate helps less (README: 0.57).
    let r_box = cv_against_light_area("cornell", &builtin::cornell_box(), BOX_SIZE, BOX_SPP);
    assert_ratio("cornell cv / light-area", r_box, 0.57, 0.005);
}

/// Every irradiance strategy on the Cornell box agrees with light-area sampling (4σ); prints
/// the irradiance variance table (no emission term: E at the downward-facing light is 0).
#[test]
fn irradiance_strategies_agree_on_the_cornell_box() {
    let scene = builtin::cornell_box();
    let la = est(Integrator::Irradiance, Strategy::LightArea);
    let base = render(&scene, &settings(BOX_SIZE, 2, 120), la, BOX_SPP);
    let v = mean_variance(&base);
    // light-centre is biased by design (its own test is above).
    for (i, &s) in Strategy::ALL.iter().enumerate() {
        if s == Strategy::LightArea || s.biased() {
            continue;
        }
        let e = est(Integrator::Irradiance, s);
        let st = render(&scene, &settings(BOX_SIZE, 2, 121 + i as u32), e, BOX_SPP);
        agree(&la.name(), &base, &e.name(), &st);
        println!(
            "cornell {:<30} irradiance variance {:.4e}  ratio to light-area {:.3}",
            e.name(),
            mean_variance(&st),
            mean_variance(&st) / v
        );
    }
}
