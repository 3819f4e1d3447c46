//! Adaptive sampling (`render --adaptive`, src/render/adaptive.rs) and statistics of pixels with
//! unequal sample counts.
//!
//! The statistical tests use fixed seeds (every run gives the same images) and state their
//! tolerance in standard errors:
//! - the pilot mode is unbiased: each of 16 image blocks' mean luminance matches a uniform
//!   render's within 4 σ (16 tests at 4 σ: family-wise false-failure rate 1e-3), and so do
//!   the image mean and the sum of the per-pixel z scores, which flags the image made 3%
//!   brighter;
//! - counts: the budget is spent (mean cost within 2 spp of --spp), every pixel has at least 2
//!   samples and the allocation follows the error (its largest count is at least 3 × the mean).

mod common;

use common::{ctx, prepare};
use pathlab::render::adaptive::{
    self, allocation, colours, pilot_weights, scale_for_mean, AdaptiveGoal, AdaptiveMode, MIN_COUNT,
};
use pathlab::render::target::{parse_target, StoppedBy};
use pathlab::render::{PreparedScene, Renderer};
use pathlab::scene::builtin;
use pathlab::stats::{PixelStats, PixelSums};
use std::sync::OnceLock;

const SIZE: u32 = 24;

fn cornell() -> &'static PreparedScene<'static> {
    static SCENE: OnceLock<&'static PreparedScene<'static>> = OnceLock::new();
    SCENE.get_or_init(|| prepare(builtin::cornell_box()))
}

fn uniform(seed: u32, spp: u64) -> PixelStats {
    let p = cornell();
    let camera = p.scene.camera(None).unwrap();
    let mut r = Renderer::new(p, &camera, &common::settings(SIZE, 4, seed)).unwrap();
    r.render_spp(spp).unwrap();
    r.sums().unwrap().stats()
}

fn adaptive_render(
    mode: AdaptiveMode,
    seed: u32,
    goal: AdaptiveGoal,
) -> (PixelSums, adaptive::AdaptiveOutcome) {
    let p = cornell();
    let camera = p.scene.camera(None).unwrap();
    let mut r = Renderer::adaptive(p, &camera, &common::settings(SIZE, 4, seed)).unwrap();
    let outcome = adaptive::render_adaptive(&mut r, mode, goal, |_| {}).unwrap();
    (r.sums().unwrap(), outcome)
}

fn spp_goal(spp: u64) -> AdaptiveGoal {
    AdaptiveGoal {
        spp: Some(spp),
        ..Default::default()
    }
}

#[test]
fn statistics_use_each_pixels_own_count() {
    // Pixel 0: samples 1, 3 (n = 2); pixel 1: 0, 0, 0, 4 (n = 4). Luminance = each value.
    let sums = |v: &[f64]| {
        let s: f64 = v.iter().sum();
        let q: f64 = v.iter().map(|x| x * x).sum();
        ([s; 4], [q; 4])
    };
    let (s0, q0) = sums(&[1.0, 3.0]);
    let (s1, q1) = sums(&[0.0, 0.0, 0.0, 4.0]);
    let mut p = PixelSums::new(2, 1, 0, vec![s0, s1], vec![q0, q1]).unwrap();
    p.add_counts(&[2, 4]);
    assert_eq!(p.counts.as_deref(), Some(&[2u64, 4][..]));
    assert_eq!(p.n, 3, "n is the mean count");
    let st = p.stats();
    // Pixel 0: mean 2, variance 2, stderr 1; pixel 1: mean 1, variance 4, stderr 1.
    assert_eq!(st.mean[0][0], 2.0);
    assert_eq!(st.mean[1][0], 1.0);
    assert_eq!(st.variance[0][0], 2.0);
    assert_eq!(st.variance[1][0], 4.0);
    assert_eq!(st.std_error[0][0], 1.0);
    assert_eq!(st.std_error[1][0], 1.0);
    // The image mean's standard error: sqrt(2/2 + 4/4) / 2.
    let (m, se) = st.image_mean(3);
    assert_eq!(m, 1.5);
    assert!((se - 2f64.sqrt() / 2.0).abs() < 1e-12, "{se}");
    assert!(st.has_error_estimate());
    // Merging equal-count sums into unequal ones adds per pixel.
    let mut q = p.clone();
    q.merge(&PixelSums::new(2, 1, 2, vec![[0.0; 4]; 2], vec![[0.0; 4]; 2]).unwrap())
        .unwrap();
    assert_eq!(q.counts.as_deref(), Some(&[4u64, 6][..]));
    // A pixel with one sample has no error estimate, so neither has the image.
    let mut one = PixelSums::new(2, 1, 0, vec![s0, s1], vec![q0, q1]).unwrap();
    one.add_counts(&[1, 4]);
    assert!(!one.stats().has_error_estimate());
}

#[test]
fn weights_are_normalised_floored_and_follow_the_noise() {
    // A 10 × 10 image of mean 1: the left half has variance 0 (only the prior), the right
    // half variance 4.
    let mut s = PixelStats::zeros(10, 10, 16);
    for y in 0..10 {
        for x in 0..10 {
            let i = y * 10 + x;
            s.luminance_mean[i] = 1.0;
            s.luminance_variance[i] = if x >= 5 { 4.0 } else { 0.0 };
        }
    }
    let w = pilot_weights(&s);
    let mean = w.iter().sum::<f64>() / w.len() as f64;
    assert!((mean - 1.0).abs() < 1e-12, "{mean}");
    // Far from the edge: sqrt(0 + 0.5²) against sqrt(4 + 0.5²), both over sqrt(1 + 0.1²).
    let ratio = w[9] / w[0];
    let want = (4.0f64 + 0.25).sqrt() / 0.5;
    assert!((ratio - want).abs() < 1e-9, "{ratio} vs {want}");
    let colours = colours(10, 10);
    let counts = allocation(&w, &colours, [0.01; 2], 0);
    assert!(counts.iter().all(|&c| c == MIN_COUNT as u64));
    let counts = allocation(&w, &colours, [100.0; 2], 0);
    assert_eq!(counts[0], (100.0 * w[0]).round() as u64);
    // The pilot's samples are kept, so no pixel gets fewer than the pilot's.
    let counts = allocation(&w, &colours, [0.01; 2], 16);
    assert!(counts.iter().all(|&c| c == 16));
    // Each colour spends the mean it is given.
    for c in &colours {
        let scale = scale_for_mean(&w, c, 16, 64.0);
        let counts = allocation(&w, &colours, [scale; 2], 16);
        let mean = c.iter().map(|&i| counts[i] as f64).sum::<f64>() / c.len() as f64;
        assert!((mean - 64.0).abs() < 0.5, "{mean}");
    }
}

#[test]
fn a_pixels_weight_leaves_out_its_own_pilot_samples_and_its_colours() {
    // What keeps the pilot mode unbiased while it keeps the pilot's samples: a pixel's weight
    // depends on none of its own pilot samples nor on any pixel of its colour of the
    // checkerboard, only on its neighbours of the other colour. A 30 × 30 image of mean 1 and
    // variance 1; pixel (10, 10) is colour 0, (10, 11) and (13, 10) colour 1.
    let mut s = PixelStats::zeros(30, 30, 16);
    s.luminance_mean.fill(1.0);
    s.luminance_variance.fill(1.0);
    let at = |x: usize, y: usize| y * 30 + x;
    let w = pilot_weights(&s);
    let mut own = s.clone();
    own.luminance_variance[at(10, 10)] = 100.0;
    own.luminance_mean[at(10, 10)] = 7.0;
    own.luminance_variance[at(12, 10)] = 100.0;
    own.luminance_mean[at(8, 8)] = 0.1;
    own.luminance_mean[at(29, 29)] = 3.0;
    assert_eq!(pilot_weights(&own)[at(10, 10)], w[at(10, 10)]);
    // A neighbour of the other colour with much more variance raises it.
    for (x, y) in [(10, 11), (13, 10)] {
        let mut other = s.clone();
        other.luminance_variance[at(x, y)] = 100.0;
        let v = pilot_weights(&other)[at(10, 10)];
        assert!(
            v > 1.2 * w[at(10, 10)],
            "({x}, {y}): {v} vs {}",
            w[at(10, 10)]
        );
    }
}

#[test]
fn the_threshold_modes_pilot_is_the_uniform_render_bit_for_bit() {
    // A budget of 8 spp is spent by the pilot: the image is the uniform 8-spp render, through
    // the per-pixel plan and the workgroup list.
    let (sums, outcome) = adaptive_render(AdaptiveMode::Threshold, 7, spp_goal(8));
    assert_eq!(outcome.stopped_by, StoppedBy::SppLimit);
    assert_eq!(outcome.pilot_spp, 8);
    let a = sums.stats();
    let u = uniform(7, 8);
    assert_eq!(a.n, 8);
    assert_eq!(a.mean, u.mean);
    assert_eq!(a.variance, u.variance);
}

#[test]
fn ragged_plans_take_each_pixels_samples_exactly_once() {
    // The refill layout's lanes share a run's samples in chunks of eight (lane_chunk in
    // shaders/render/entry.wgsl). With every sample whose index is a multiple of 5 made NaN
    // (dropped and counted), a pixel whose samples 0 .. n were each taken once drops
    // ceil(n / 5): a chunk taken twice, skipped, or given another pixel's indices changes
    // the count. The threshold mode's counts differ within runs of eight pixels.
    let p = cornell();
    let camera = p.scene.camera(None).unwrap();
    let settings = common::settings(SIZE, 4, 3);
    let mut r = Renderer::adaptive_with_injected_nans(p, &camera, &settings, 5).unwrap();
    let outcome =
        adaptive::render_adaptive(&mut r, AdaptiveMode::Threshold, spp_goal(96), |_| {}).unwrap();
    let sums = r.sums().unwrap();
    let counts: Vec<u64> = (0..(SIZE * SIZE) as usize).map(|i| sums.count(i)).collect();
    let ragged = counts
        .chunks(8)
        .filter(|run| run.iter().min() != run.iter().max())
        .count();
    assert!(
        ragged >= 10,
        "only {ragged} runs of eight pixels have unequal counts"
    );
    assert!(outcome.max_count >= 3 * outcome.min_count, "{outcome:?}");
    let want: u64 = counts.iter().map(|n| n.div_ceil(5)).sum();
    assert_eq!(outcome.report.dropped_samples, want);
}

/// The mean luminance of `a` minus `b` over the pixels with `inside`, over its standard
/// error (each pixel's variance over its own count).
fn z_of_region(a: &PixelStats, b: &PixelStats, inside: impl Fn(usize) -> bool, scale: f64) -> f64 {
    let (mut d, mut v, mut k) = (0.0, 0.0, 0.0);
    for i in 0..a.luminance_mean.len() {
        if inside(i) {
            d += scale * a.luminance_mean[i] as f64 - b.luminance_mean[i] as f64;
            v += scale * scale * a.luminance_variance_of_mean(i) + b.luminance_variance_of_mean(i);
            k += 1.0;
        }
    }
    (d / k) / (v.sqrt() / k)
}

#[test]
fn the_pilot_mode_is_unbiased_and_spends_its_budget_where_the_error_is() {
    let (sums, outcome) = adaptive_render(AdaptiveMode::Pilot, 3, spp_goal(128));
    let a = sums.stats();
    let u = uniform(1000, 256);
    // The budget: pilot plus final stage, a mean of 128 per pixel (rounding and the minimum
    // count may add a little).
    assert!(
        (outcome.cost_spp - 128.0).abs() <= 2.0,
        "cost {} spp",
        outcome.cost_spp
    );
    assert!(outcome.min_count >= MIN_COUNT as u64);
    assert!(
        outcome.max_count as f64 >= 3.0 * a.n as f64,
        "counts {}..{} around a mean of {}",
        outcome.min_count,
        outcome.max_count,
        a.n
    );
    // Unbiased: 16 blocks of 6 × 6 pixels, and the whole image, within 4 σ.
    let w = SIZE as usize;
    for by in 0..4 {
        for bx in 0..4 {
            let z = z_of_region(&a, &u, |i| (i % w) / 6 == bx && (i / w) / 6 == by, 1.0);
            assert!(z.abs() < 4.0, "block ({bx}, {by}): z = {z:.2}");
        }
    }
    let z = z_of_region(&a, &u, |_| true, 1.0);
    assert!(z.abs() < 4.0, "image: z = {z:.2}");
    // The sum of the per-pixel z scores over sqrt(P): N(0, 1) without bias (a little wider, as
    // each z is a Student t of at least 13 degrees of freedom here: sd at most 1.09), and
    // more sensitive to a relative shift than the image mean, which the light dominates.
    let z = mean_pixel_z(&a, &u, 1.0);
    assert!(z.abs() < 4.0, "per-pixel z: {z:.2}");
    // The same test sees the image made 3% brighter.
    let z3 = mean_pixel_z(&a, &u, 1.03);
    assert!(z3 > 4.0, "3% brighter: z = {z3:.2}");
    // The threshold mode at the same budget, for the README's figure (printed, not asserted:
    // its bias is a property of the mode, measured here, not a bound the suite keeps).
    let (t, _) = adaptive_render(AdaptiveMode::Threshold, 3, spp_goal(128));
    eprintln!(
        "per-pixel z against the uniform render: pilot {z:.2} (3% brighter {z3:.2}), \
         threshold {:.2}",
        mean_pixel_z(&t.stats(), &u, 1.0)
    );
}

/// Σ_i z_i / sqrt(P) of the per-pixel luminance z scores of `scale` · `a` against `b`.
fn mean_pixel_z(a: &PixelStats, b: &PixelStats, scale: f64) -> f64 {
    let p = a.luminance_mean.len();
    let sum: f64 = (0..p)
        .map(|i| {
            let d = scale * a.luminance_mean[i] as f64 - b.luminance_mean[i] as f64;
            let v =
                scale * scale * a.luminance_variance_of_mean(i) + b.luminance_variance_of_mean(i);
            if v > 0.0 {
                d / v.sqrt()
            } else {
                0.0
            }
        })
        .sum();
    sum / (p as f64).sqrt()
}

#[test]
fn the_threshold_mode_stops_at_its_target() {
    let target = parse_target("p95:25%").unwrap();
    let goal = AdaptiveGoal {
        target: Some(target),
        spp: Some(4096),
        ..Default::default()
    };
    let (sums, outcome) = adaptive_render(AdaptiveMode::Threshold, 5, goal);
    assert!(
        matches!(outcome.stopped_by, StoppedBy::Target | StoppedBy::Converged),
        "{:?}",
        outcome.stopped_by
    );
    let reached = outcome.reached.unwrap();
    let p95 = sums.stats().relative_error_quantile(0.95);
    assert_eq!(reached, p95);
    assert!(p95 <= 0.25, "p95 {p95}");
    // Pixels took unequal counts, and fewer in total than a uniform render reaching the same
    // threshold in every pixel would (the largest count, everywhere).
    assert!(outcome.max_count > outcome.min_count);
    assert!(outcome.cost_spp < outcome.max_count as f64);
}

#[test]
fn the_command_line_writes_per_pixel_counts_and_refuses_what_it_cannot_do() {
    let _ = ctx();
    let dir = common::temp_dir("adaptive-cli");
    let exr = dir.join("a.exr");
    let exr_arg = exr.to_str().unwrap();
    common::pathlab_ok(
        &dir,
        &[
            "render",
            "--adaptive",
            "--spp",
            "32",
            "--width",
            "16",
            "-q",
            "-o",
            exr_arg,
        ],
    );
    let img = pathlab::output::read_exr(&exr).unwrap();
    let spp = img.spp.unwrap();
    assert!(spp.iter().any(|&n| n != spp[0]), "counts differ by pixel");
    assert!(spp.iter().all(|&n| n >= MIN_COUNT));
    assert_eq!(
        img.attributes.get("adaptive").map(String::as_str),
        Some("pilot")
    );
    let lv = img.luminance_variance.expect("a variance.Y channel");
    assert_eq!(lv.len(), 256);
    assert!(lv.iter().any(|&v| v > 0.0));

    for (args, says) in [
        (
            vec!["--sampler", "sobol"],
            "--adaptive needs independent samples",
        ),
        (
            vec!["--integrator", "direct"],
            "--adaptive renders with the path integrator only",
        ),
        (
            vec!["--tile-pixels", "64"],
            "which --adaptive does not support",
        ),
        (
            vec!["--checkpoint", "adaptive.state"],
            "--adaptive renders in one go",
        ),
    ] {
        let bad = dir.join("bad.png");
        let base = ["render", "--adaptive", "--spp", "8", "--width", "16", "-o"];
        let all: Vec<&str> = base
            .iter()
            .copied()
            .chain([bad.to_str().unwrap()])
            .chain(args.iter().copied())
            .collect();
        let err = common::pathlab_err(&dir, &all);
        assert!(err.contains(says), "{args:?}: {err}");
        assert!(!bad.exists(), "{args:?}: no output file");
    }
}

/// `scenes/cornell-box-lamp.gltf`, the concentrated-noise scene of README "Adaptive sampling",
/// is what it says: the ceiling light (radiance 17, 12, 4) and a second light of radiance 60
/// whose shade hides it from the camera, so emitters seen directly (depth 1) never exceed the
/// ceiling light's 17, while with bounces the lamp lights the floor around the shade: the
/// bottom-left quarter of the image (where the shade stands) is brighter than in the same box
/// without the lamp (the scene's own ceiling light only), by far more than 6 standard errors.
#[test]
fn the_lamp_scene_hides_a_bright_light_behind_its_shade() {
    let load = |name: &str| {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("scenes")
            .join(name);
        pathlab::scene::gltf::load(&path).unwrap_or_else(|e| panic!("{name}: {e}"))
    };
    let lamp = prepare(load("cornell-box-lamp.gltf"));
    let plain = prepare(load("cornell-box.gltf"));
    assert_eq!(lamp.scene.triangle_count(), 44);
    let emitters = lamp.scene.area_lights.len();
    assert_eq!(emitters, plain.scene.area_lights.len() + 2);
    let e = pathlab::integrator::Estimator::default();
    let direct = common::render(lamp, &common::settings(32, 1, 5), e, 8);
    let brightest = direct.mean.iter().flatten().fold(0.0f32, |m, &v| m.max(v));
    assert!(
        (16.0..=17.0 + 1e-3).contains(&brightest),
        "brightest pixel seen directly {brightest}: the ceiling light (17) and not the lamp (60)"
    );
    // The quarter of the image with the shade (x < w/2, y > h/2 in image rows): the lamp's
    // light leaves through the gaps onto the floor around it.
    let quarter = |s: &PixelStats| {
        let (w, h) = (s.width as usize, s.height as usize);
        let (mut sum, mut var) = (0.0f64, 0.0f64);
        for y in h / 2..h {
            for x in 0..w / 2 {
                let i = y * w + x;
                sum += s.luminance_mean[i] as f64;
                var += s.luminance_variance[i] as f64 / s.n as f64;
            }
        }
        (sum, var.sqrt())
    };
    let (with, se_with) = quarter(&common::render(lamp, &common::settings(32, 4, 5), e, 256));
    let (without, se_without) =
        quarter(&common::render(plain, &common::settings(32, 4, 5), e, 256));
    let z = (with - without) / (se_with.hypot(se_without));
    eprintln!(
        "brightest seen directly {brightest}; lamp quarter {with:.2} vs {without:.2}, z = {z:.1}"
    );
    assert!(
        z > 6.0,
        "the lamp's quarter {with} vs {without} without it: z = {z}"
    );
    // The dim room of the same lamp (scenes/cornell-box-dim-lamp.gltf): no blocks, the ceiling
    // light at 0.3 of its radiance, the lamp as before, hidden too.
    let dim = prepare(load("cornell-box-dim-lamp.gltf"));
    assert_eq!(dim.scene.triangle_count(), 24);
    assert_eq!(dim.scene.area_lights.len(), emitters);
    let direct = common::render(dim, &common::settings(32, 1, 5), e, 8);
    let brightest = direct.mean.iter().flatten().fold(0.0f32, |m, &v| m.max(v));
    assert!(
        (0.3 * 16.0..=0.3 * 17.0 + 1e-3).contains(&brightest),
        "dim room: brightest pixel seen directly {brightest}: its ceiling light (5.1), not the lamp"
    );
}
