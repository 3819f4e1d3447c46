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
    // Device seconds by timestamp queries: present where the adapter has them (how long they
    // are is a benchmark's business, not a test's).
    match (ctx().timestamps, report.gpu_seconds) {
        (true, Some(g)) => assert!(g.is_finite() && g > 0.0, "gpu {g} s"),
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

/// The Cornell box without emission, lit by a constant environment through its open front: the
/// specialised kernel (no light sampling, brute force) and the general one (light sampling and
/// BVH compiled in) estimate the same image. Expected: equal image means per channel within 4
/// combined standard errors (independent seeds, so the two errors are independent). The light
/// must reach the image (a black scene would make any two kernels agree).
#[test]
fn kernel_without_lights_matches_general_kernel() {
    let mut scene = builtin::cornell_box();
    for m in &mut scene.materials {
        m.emission = glam::Vec3::ZERO;
    }
    scene.collect_area_lights();
    assert!(scene.area_lights.is_empty());
    scene.environment = Some(pathlab::light::Environment::constant(glam::Vec3::ONE));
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
    let s = settings(24, 24, 4, false, 2);
    let mut g = settings(24, 24, 4, false, 3);
    g.general_kernel = true;
    let a = render(&scene, &s, 32).stats();
    let b = render(&scene, &g, 32).stats();
    for c in 0..3 {
        let ((ma, ea), (mb, eb)) = (image_mean(&a, c), image_mean(&b, c));
        // The sky lights the box: mean radiance well above 0 (about 0.4 here).
        assert!(
            ma > 0.1,
            "channel {c}: image mean {ma}: the scene is not lit"
        );
        let z = (ma - mb) / (ea * ea + eb * eb).sqrt();
        assert!(
            z.abs() < 4.0,
            "channel {c}: specialised {ma:.5} ± {ea:.1e}, general {mb:.5} ± {eb:.1e}: {z:.2} σ"
        );
    }
}

// ---------------------------------------------------------------------------------------------
// Precision of the accumulator over many samples
// ---------------------------------------------------------------------------------------------

/// Max depth 1 in the furnace makes every sample exactly L_e. 32 × 32 pixels run 64 sample
/// slices, so 2^17 samples per pixel are 256 f32 additions to each accumulator entry, folded
/// into the host's f64 totals every 32 ([`pathlab::render::FOLD_ADDITIONS`]); the mean must still
/// be L_e to 1e-6 relative. The test can fail: with the folds turned off (`FOLD_ADDITIONS` raised
/// to 2^30, tried once) the f32 sums drift and the mean is off by more than 1e-6 (see
/// tests/README.md).
#[test]
fn accumulator_keeps_precision_over_millions_of_samples() {
    let le = 0.1f32;
    let scene = builtin::furnace_sphere(0.5, le, 0);
    let s = settings(32, 32, 1, false, 1);
    let spp = 1u64 << 17;
    let sums = render(&scene, &s, spp);
    let worst = sums
        .sum
        .iter()
        .flat_map(|p| &p[..3])
        .map(|&x| (x / sums.n as f64 - le as f64).abs() / le as f64)
        .fold(0.0f64, f64::max);
    eprintln!("after {spp} samples the mean's worst relative error is {worst:.2e}");
    assert!(
        worst < 1e-6,
        "after {spp} samples the mean is off by {worst:.2e} (relative)"
    );
}

// ---------------------------------------------------------------------------------------------
// NaN and Inf never reach the image
// ---------------------------------------------------------------------------------------------

/// A stiff scene at `off`: a tiny, very bright light, grazing geometry, a degenerate triangle.
fn stiff_scene(off: glam::Vec3) -> Scene {
    use glam::Vec3;
    use pathlab::scene::Material;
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
    scene
}

const STIFF_SIZE: u32 = 24;

/// The stiff scene at `off` rendered (512 spp, max depth 6, Russian roulette): every pixel must
/// be finite (and no sample dropped, as [`render`] asserts). Returns the floor's deviation from
/// its closed form in standard errors (see below).
fn stiff_render(off: glam::Vec3) -> f64 {
    let scene = stiff_scene(off);
    let (w, h) = (STIFF_SIZE, STIFF_SIZE);
    let stats = render(&scene, &settings(w, h, 6, true, 9), 512).stats();
    assert!(stats.mean.iter().flatten().all(|x| x.is_finite()));
    assert!(stats.variance.iter().flatten().all(|x| x.is_finite()));

    // Expected: the floor's radiance from the tiny light alone, ρ/π · L_e · A · h² / r⁴ (the
    // light is 1e-3 across at r ≥ 0.5 and faces straight down; nothing else is lit that the
    // camera sees), averaged over each pixel by a 32 × 32 quadrature of the camera's jitter, in
    // f64 from the f32 vertices the scene stores. Compared over the pixels whose footprint is
    // all floor: the sum of their means against the sum of the expected values, within 4
    // standard errors of that sum (pixels independent).
    let light = scene.positions[scene.positions.len() - 1].map(|v| v.as_dvec3());
    let area = 0.5 * (light[1] - light[0]).cross(light[2] - light[0]).length();
    let centre = (light[0] + light[1] + light[2]) / 3.0;
    let floor_y = (off.y) as f64;
    let height = centre.y - floor_y;
    let cam = scene.camera(None).unwrap();
    let (eye, fwd, up, right) = (
        cam.position.as_dvec3(),
        cam.forward.as_dvec3(),
        cam.up.as_dvec3(),
        cam.right().as_dvec3(),
    );
    let tan = (0.5 * cam.yfov as f64).tan();
    let q = 32;
    let (mut sum_mean, mut sum_want, mut sum_var, mut used) = (0.0, 0.0, 0.0, 0);
    for py in 0..h {
        for px in 0..w {
            let mut want = 0.0;
            let mut all_floor = true;
            for k in 0..q * q {
                let jx = ((k % q) as f64 + 0.5) / q as f64;
                let jy = ((k / q) as f64 + 0.5) / q as f64;
                let ndc_x = (px as f64 + jx) / w as f64 * 2.0 - 1.0;
                let ndc_y = (py as f64 + jy) / h as f64 * 2.0 - 1.0;
                let d = (fwd + ndc_x * tan * right - ndc_y * tan * up).normalize();
                let t = (floor_y - eye.y) / d.y;
                let p = eye + t * d;
                let rel = p - off.as_dvec3();
                if !(t > 0.0 && rel.x.abs() < 0.95 && rel.z.abs() < 0.95) {
                    all_floor = false;
                    break;
                }
                let r2 = (centre - p).length_squared();
                want += 0.8 / std::f64::consts::PI * 1.0e9 * area * height * height / (r2 * r2);
            }
            // Leave out the floor pixels in front of which the camera sees the light itself.
            let to_light = (centre - eye).normalize();
            let pixel_dir = {
                let ndc_x = (px as f64 + 0.5) / w as f64 * 2.0 - 1.0;
                let ndc_y = (py as f64 + 0.5) / h as f64 * 2.0 - 1.0;
                (fwd + ndc_x * tan * right - ndc_y * tan * up).normalize()
            };
            if !all_floor || pixel_dir.angle_between(to_light) < 3.0 * tan / h as f64 {
                continue;
            }
            let i = (py * w + px) as usize;
            sum_mean += stats.mean[i][1] as f64;
            sum_var += stats.variance[i][1] as f64 / stats.n as f64;
            sum_want += want / (q * q) as f64;
            used += 1;
        }
    }
    assert!(used > 40, "{used} pixels of floor");
    let z = (sum_mean - sum_want) / sum_var.sqrt();
    eprintln!(
        "stiff scene at {off}: {used} floor pixels, mean {:.4}, expected {:.4}, standard error {:.2e} \
         ({:.3}%), {z:.2} σ",
        sum_mean / used as f64,
        sum_want / used as f64,
        sum_var.sqrt() / used as f64,
        100.0 * sum_var.sqrt() / sum_mean
    );
    z
}

/// Near the origin (|offset| 23) the floor is what the light gives it: |z| < 4 (see
/// [`stiff_render`]).
#[test]
fn stiff_scene_stays_finite_and_matches_the_closed_form() {
    let z = stiff_render(glam::Vec3::new(10.0, -20.0, 5.0));
    assert!(
        z.abs() < 4.0,
        "the floor under the tiny light: {z:.2} σ off"
    );
}

/// The same closed form 2.3e2, 7.6e2, 2.3e3 and 2.3e4 units from the origin (at 2.3e4 the 1e-3
/// light is two f32 ulps across; the closed form uses its stored vertices). The kernels see the
/// scene relative to its render origin (`PreparedScene::shift`); in world coordinates
/// `offset_ray`'s margin, 3e-5 × |p|, lifted the shading point toward the light and the floor
/// read +0.4% (1.2 σ), +1.4% (4.0 σ), +4.3% (10.1 σ) and 0 (the point lifted past the light)
/// here (tests/README.md).
#[test]
fn stiff_scene_far_from_the_origin_matches_the_closed_form() {
    for s in [0.1, 1.0 / 3.0, 1.0, 10.0] {
        let z = stiff_render(s * glam::Vec3::new(1.0e3, -2.0e3, 5.0e2));
        assert!(
            z.abs() < 4.0,
            "the floor under the tiny light at {s} × (1e3, -2e3, 5e2): {z:.2} σ off"
        );
    }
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

// ---------------------------------------------------------------------------------------------
// A time-limited render sizes its passes from the time left, so a small image's pass of
// thousands of samples cannot overrun a short --time (16×16 took 3.3 s for --time 0.5 before)
// ---------------------------------------------------------------------------------------------

#[test]
fn time_limited_passes_start_small_and_at_most_double() {
    let scene = common::prepare(builtin::cornell_box());
    let camera = scene.scene.camera(None).unwrap();
    let mut r = Renderer::new(scene, &camera, &settings(16, 16, 2, false, 1)).unwrap();
    // Without a time limit the first pass of a 16×16 image is thousands of samples per pixel.
    assert!(r.pass_spp() >= 1024, "pass {}", r.pass_spp());
    let mut seen = Vec::new();
    let stop = pathlab::render::Stop {
        spp: Some(4096),
        time: Some(std::time::Duration::from_secs(3600)),
    };
    r.render(stop, |done| seen.push(done)).unwrap();
    assert_eq!(
        seen[0], 8,
        "the first pass is one row of workgroups' samples"
    );
    for w in seen.windows(2) {
        assert!(
            w[1] <= 3 * w[0],
            "a pass at most doubles the samples: {seen:?}"
        );
    }
    assert_eq!(*seen.last().unwrap(), 4096);
}

// ---------------------------------------------------------------------------------------------
// Hoisted triangles (src/bvh/hoist.rs): the same estimate as one BVH over every triangle
// ---------------------------------------------------------------------------------------------

#[test]
fn hoisting_the_large_triangles_keeps_the_estimate() {
    // The Cornell box with a 6,400-triangle sphere: the BVH kernel tests the box's walls and
    // blocks ahead of a BVH of the sphere. The same scene prepared with one tree over all
    // triangles must give the same image: with the same seed the same paths (the two ray casts
    // differ only in rounding, at the straight-line test's 1e-5 of the scene's size), so nearly
    // every pixel agrees to 1e-4; with another seed the image means agree within 4 standard
    // errors of their difference (expected difference 0).
    let scene = common::cornell_with_sphere(40, 80);
    let hoisted = common::prepare(scene.clone());
    assert!(!hoisted.hoisted.is_empty(), "nothing hoisted");
    let whole = Box::leak(Box::new(
        pathlab::render::PreparedScene::with_hoisting(ctx(), scene.clone(), false).unwrap(),
    ));
    assert!(whole.hoisted.is_empty());
    // Cut-out materials hoist nothing (their ray casts walk a ray's hits in order).
    let mut cut = scene.clone();
    let m = cut.material_ids[0] as usize;
    cut.materials[m].alpha_mode = pathlab::scene::AlphaMode::Mask;
    let cut = pathlab::render::PreparedScene::new(ctx(), cut).unwrap();
    assert!(
        cut.hoisted.is_empty(),
        "cut-out materials and hoisted triangles"
    );
    let camera = scene.camera(None).unwrap();
    let run = |p: &'static pathlab::render::PreparedScene<'static>, seed: u32| {
        let mut r = Renderer::new(p, &camera, &settings(32, 32, 8, false, seed)).unwrap();
        r.render_spp(64).unwrap();
        r.sums().unwrap().stats()
    };
    let (a, b) = (run(hoisted, 5), run(whole, 5));
    let same = (0..a.mean.len())
        .filter(|&i| {
            (0..3).all(|c| (a.mean[i][c] - b.mean[i][c]).abs() <= 1e-4 * b.mean[i][c].max(1e-2))
        })
        .count();
    assert!(
        same as f64 >= 0.99 * a.mean.len() as f64,
        "same seed: only {same} of {} pixels agree",
        a.mean.len()
    );
    let c = run(hoisted, 6);
    for ch in 0..3 {
        let ((m1, s1), (m2, s2)) = (c.image_mean(ch), b.image_mean(ch));
        let z = (m1 - m2) / (s1 * s1 + s2 * s2).sqrt();
        assert!(
            z.abs() < 4.0,
            "channel {ch}: hoisted {m1} ± {s1}, whole tree {m2} ± {s2}: z = {z:.2}"
        );
    }
}
