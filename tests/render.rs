//! End-to-end tests of the path tracer on the Vulkan adapter (lavapipe in CI).
//!
//! Every Monte Carlo assertion states its expected value and a tolerance in standard errors of
//! the image mean; seeds are fixed, so each run is reproducible.

mod common;

use common::ctx;
use pathlab::render::{RenderSettings, Renderer};
use pathlab::scene::{builtin, Scene};
use pathlab::stats::{PixelStats, PixelSums};

fn render(scene: &Scene, settings: &RenderSettings, spp: u64) -> PixelSums {
    let prepared = common::prepare(scene.clone());
    let camera = scene.camera(None).unwrap();
    let mut r = Renderer::new(prepared, &camera, settings).unwrap();
    let report = r.render_spp(spp).unwrap();
    assert_eq!(report.spp, spp);
    assert_eq!(report.dropped_samples, 0, "no sample may be NaN or Inf");
    // Device seconds by timestamp queries: present where the adapter has them, and within the
    // render's wall-clock span.
    match (ctx().timestamps, report.gpu_seconds) {
        (true, Some(g)) => assert!(
            g > 0.0 && g <= report.seconds * 1.01 + 1e-3,
            "gpu {g} s, wall {} s",
            report.seconds
        ),
        (false, None) => {}
        (t, g) => panic!("timestamps {t} but gpu seconds {g:?}"),
    }
    r.sums().unwrap()
}

fn image_mean(stats: &PixelStats, c: usize) -> (f64, f64) {
    stats.image_mean(c)
}

fn settings(width: u32, height: u32, max_depth: u32, rr: bool, seed: u32) -> RenderSettings {
    RenderSettings {
        width,
        height,
        max_depth,
        seed,
        rr_depth: rr.then_some(2),
        ..Default::default()
    }
}

// ---------------------------------------------------------------------------------------------
// Closed-sphere furnace: expected value L_e (1 − ρ^d) / (1 − ρ) in every pixel
// ---------------------------------------------------------------------------------------------

fn furnace(albedo: f32, rr: bool) {
    let le = 1.0f32;
    let depth = 6u32;
    let scene = builtin::furnace_sphere(albedo, le, 2);
    let sums = render(&scene, &settings(32, 32, depth, rr, 7), 128);
    let stats = sums.stats();
    let expected = pathlab::closed_form::furnace(albedo as f64, le as f64, depth);
    for c in 0..3 {
        let (mean, se) = image_mean(&stats, c);
        assert!(se > 0.0 || (mean - expected).abs() < 1e-4);
        let z = (mean - expected) / se.max(1e-12);
        assert!(
            z.abs() < 4.0,
            "albedo {albedo}, RR {rr}, channel {c}: mean {mean:.6}, expected {expected:.6}, \
             standard error {se:.2e}, {z:.2} standard errors off"
        );
    }
}

#[test]
fn furnace_albedo_half_no_rr() {
    furnace(0.5, false);
}

#[test]
fn furnace_albedo_half_rr() {
    furnace(0.5, true);
}

#[test]
fn furnace_albedo_0_9_no_rr() {
    furnace(0.9, false);
}

#[test]
fn furnace_albedo_0_9_rr() {
    furnace(0.9, true);
}

/// Max depth 1 shows emitters only: in the furnace every sample is exactly L_e, zero variance.
#[test]
fn furnace_depth_one_is_exactly_emission() {
    let scene = builtin::furnace_sphere(0.9, 2.5, 1);
    let stats = render(&scene, &settings(16, 16, 1, false, 3), 4).stats();
    for (m, v) in stats.mean.iter().zip(&stats.variance) {
        for c in 0..3 {
            assert!((m[c] - 2.5).abs() < 1e-6, "mean {}", m[c]);
            assert!(v[c].abs() < 1e-9, "variance {}", v[c]);
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Determinism and seeds
// ---------------------------------------------------------------------------------------------

#[test]
fn same_seed_same_image_bit_for_bit_different_seed_same_mean() {
    let scene = builtin::cornell_box();
    let s = settings(48, 48, 5, true, 11);
    let a = render(&scene, &s, 16);
    let b = render(&scene, &s, 16);
    assert_eq!(
        a.sum, b.sum,
        "same seed must give the same sums bit for bit"
    );
    assert_eq!(a.sum_sq, b.sum_sq);
    let c = render(&scene, &settings(48, 48, 5, true, 12), 16);
    assert_ne!(a.sum, c.sum, "a different seed must give a different image");
    let (sa, sc) = (a.stats(), c.stats());
    let (ma, ea) = image_mean(&sa, 3);
    let (mc, ec) = image_mean(&sc, 3);
    let z = (ma - mc) / (ea * ea + ec * ec).sqrt();
    assert!(
        z.abs() < 4.0,
        "seeds 11 and 12: image means {ma:.5} and {mc:.5} differ by {z:.2} standard errors"
    );
}

/// Splitting the same samples into passes of another size changes only the order of additions:
/// the means agree to f32 rounding.
#[test]
fn pass_size_does_not_change_the_estimate() {
    let scene = builtin::cornell_box();
    let mut s1 = settings(32, 32, 4, false, 5);
    s1.pass_spp = Some(1);
    let mut s8 = s1.clone();
    s8.pass_spp = Some(8);
    let a = render(&scene, &s1, 16).stats();
    let b = render(&scene, &s8, 16).stats();
    for (x, y) in a.mean.iter().zip(&b.mean) {
        for c in 0..3 {
            assert!(
                (x[c] - y[c]).abs() <= 1e-5 * x[c].abs().max(1.0),
                "{} vs {}",
                x[c],
                y[c]
            );
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Specialisation: a scene without area lights runs a kernel without light sampling, and gives
// what the general kernel gives.
// ---------------------------------------------------------------------------------------------

#[test]
fn kernel_without_lights_matches_general_kernel() {
    // The furnace with emission but no light sampling is not possible (emitters are lights), so
    // use a scene whose emitters are all degenerate: nothing to sample, nothing to hit.
    let mut scene = builtin::cornell_box();
    for m in &mut scene.materials {
        m.emission = glam::Vec3::ZERO;
    }
    scene.collect_area_lights();
    assert!(scene.area_lights.is_empty());
    let special = pathlab::render::kernel::KernelFeatures::of_scene(&scene);
    assert!(!special.area_lights);
    let k = pathlab::render::kernel::kernel(&special, &Default::default(), &Default::default())
        .unwrap();
    assert!(
        !k.has_global("lights"),
        "no light buffer in the light-less kernel"
    );
    assert!(
        !k.has_function("pick_light"),
        "no light-selection code in the light-less kernel"
    );
    let s = settings(16, 16, 4, false, 2);
    let mut g = s.clone();
    g.general_kernel = true;
    let a = render(&scene, &s, 4);
    let b = render(&scene, &g, 4);
    assert_eq!(a.sum, b.sum, "both kernels see a black scene");
    assert!(a.sum.iter().all(|p| p.iter().all(|&x| x == 0.0)));
}

// ---------------------------------------------------------------------------------------------
// Precision of the accumulator over many samples
// ---------------------------------------------------------------------------------------------

/// Max depth 1 in the furnace makes every sample exactly L_e. After 2^18 samples per pixel
/// (many folds of the GPU's f32 sums into the host's f64 totals) the mean must still be L_e to
/// 1e-5 relative, where a plain f32 running sum of the same samples is off by 2.5e-3.
#[test]
fn accumulator_keeps_precision_over_millions_of_samples() {
    let le = 0.1f32;
    let scene = builtin::furnace_sphere(0.5, le, 0);
    let mut s = settings(8, 1, 1, false, 1);
    s.pass_spp = Some(256);
    let spp = 1u64 << 18;
    let stats = render(&scene, &s, spp).stats();

    // The test can fail: a plain f32 running sum of these samples drifts.
    let mut naive = 0.0f32;
    for _ in 0..spp {
        naive += le;
    }
    let naive_rel = (naive as f64 / spp as f64 - le as f64).abs() / le as f64;
    assert!(
        naive_rel > 1e-3,
        "plain f32 summation is off by {naive_rel:.2e}"
    );

    for m in &stats.mean {
        for &x in m {
            let rel = (x as f64 - le as f64).abs() / le as f64;
            assert!(
                rel < 1e-5,
                "after {spp} samples the mean is {x} (relative error {rel:.2e})"
            );
        }
    }
}

// ---------------------------------------------------------------------------------------------
// NaN and Inf never reach the image
// ---------------------------------------------------------------------------------------------

/// A stiff scene: a tiny, very bright light, grazing geometry, a degenerate triangle and a scene
/// far from the origin. Every pixel must come out finite.
#[test]
fn stiff_scene_stays_finite() {
    use glam::Vec3;
    use pathlab::scene::Material;
    // Far from the origin, but not so far that a 1e-3 light is lost to f32 rounding (ulp 6e-5).
    let off = Vec3::new(1.0e3, -2.0e3, 5.0e2);
    let mut scene = Scene {
        name: "stiff".into(),
        ..Default::default()
    };
    scene.materials.push(Material::diffuse(Vec3::splat(0.8)));
    scene
        .materials
        .push(Material::emitter(Vec3::ZERO, Vec3::splat(1.0e9), true));
    // A floor, a wall at a grazing angle to the camera, a degenerate sliver.
    scene.push_quad(
        off + Vec3::new(-1.0, 0.0, -1.0),
        off + Vec3::new(-1.0, 0.0, 1.0),
        off + Vec3::new(1.0, 0.0, 1.0),
        off + Vec3::new(1.0, 0.0, -1.0),
        0,
    );
    scene.push_quad(
        off + Vec3::new(-1.0, 0.0, -1.0),
        off + Vec3::new(1.0, 0.0, -1.0),
        off + Vec3::new(1.0, 1e-4, -1.0),
        off + Vec3::new(-1.0, 1e-4, -1.0),
        0,
    );
    scene.push_triangle([off, off + Vec3::X, off + 2.0 * Vec3::X], 0);
    // A light of area 5e-7 at half a unit, radiance 1e9.
    let l = off + Vec3::new(0.0, 0.5, 0.0);
    scene.push_triangle(
        [
            l,
            l + Vec3::new(1e-3, 0.0, 0.0),
            l + Vec3::new(0.0, 0.0, 1e-3),
        ],
        1,
    );
    scene.collect_area_lights();
    assert_eq!(scene.area_lights.len(), 1);
    scene.cameras.push(pathlab::scene::Camera::look_at(
        off + Vec3::new(0.0, 0.3, 2.0),
        off,
        Vec3::Y,
        1.0,
    ));
    let stats = render(&scene, &settings(24, 24, 6, true, 9), 8).stats();
    assert!(stats.mean.iter().flatten().all(|x| x.is_finite()));
    assert!(stats.variance.iter().flatten().all(|x| x.is_finite()));
    // The floor fills about a quarter of the view (the rest is black background).
    let lit = stats.mean.iter().filter(|m| m[1] > 0.0).count();
    assert!(
        lit > stats.mean.len() / 8,
        "the tiny light must light the floor ({lit} pixels lit)"
    );
}

// ---------------------------------------------------------------------------------------------
// Folds are due by f32 additions per entry, not by samples: a pass of 1 spp still adds once
// ---------------------------------------------------------------------------------------------

#[test]
fn passes_smaller_than_a_dispatch_fold_every_32_additions() {
    let scene = common::prepare(builtin::cornell_box());
    let camera = scene.scene.camera(None).unwrap();
    // 256×256 has one sample slice, so every pass adds once to every entry.
    let folds = |pass_spp: u32| {
        let s = RenderSettings {
            pass_spp: Some(pass_spp),
            ..settings(256, 256, 1, false, 1)
        };
        let mut r = Renderer::new(scene, &camera, &s).unwrap();
        r.render_spp(64).unwrap();
        let before = r.generation();
        let sums = r.sums().unwrap();
        assert_eq!(sums.n, 64);
        (before, r.generation())
    };
    // 64 one-sample passes: 64 additions, folds at 32 and 64 (none left for `sums`).
    assert_eq!(folds(1), (2, 2));
    // 8 passes of 8 samples: 8 additions, the only fold is the one `sums` makes.
    assert_eq!(folds(8), (0, 1));
}
