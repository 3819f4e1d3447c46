//! `pathlab diff` and the per-pixel error figures (`--target-error p95:…`).
//!
//! The statistical tests use fixed seeds, so every run gives the same images and verdicts; each
//! states what it expects and by how much it may miss:
//! - two independent renders of one scene are called different at most as often as α allows,
//!   counted over 20 seed pairs at each of three sample counts, with the count bounded by the
//!   binomial tail P(X ≥ k) < 1e-3;
//! - a light 1% brighter is called different at the sample count that gives the global-mean
//!   test 99% power, computed from a pilot render's variance;
//! - a single wrong pixel is called different and is the saturated pixel of the z map;
//! - files of different sizes, missing files and bad options are exit status 2.

mod common;

use common::{prepare, render};
use pathlab::diff::special::{normal_two_sided_p, normal_two_sided_quantile};
use pathlab::diff::{significance, DiffImage};
use pathlab::integrator::Estimator;
use pathlab::output::{write_exr, ImageMeta};
use pathlab::render::target::{parse_target, ErrorMetric};
use pathlab::scene::builtin;
use pathlab::stats::{PixelStats, RELATIVE_ERROR_EPSILON};
use std::path::{Path, PathBuf};
use std::process::Command;

const ALPHA: f64 = 0.01;
const SIZE: u32 = 16;

fn pathlab() -> Command {
    Command::new(env!("CARGO_BIN_EXE_pathlab"))
}

fn cornell(seed: u32, spp: u64) -> PixelStats {
    use std::sync::OnceLock;
    static SCENE: OnceLock<&'static pathlab::render::PreparedScene<'static>> = OnceLock::new();
    let p = SCENE.get_or_init(|| prepare(builtin::cornell_box()));
    render(
        p,
        &common::settings(SIZE, 8, seed),
        Estimator::default(),
        spp,
    )
}

fn write(dir: &Path, name: &str, stats: &PixelStats) -> PathBuf {
    let path = dir.join(name);
    let meta = ImageMeta {
        spp: stats.n,
        scene: "test".into(),
        ..Default::default()
    };
    write_exr(&path, stats, &meta).unwrap();
    path
}

/// P(X ≥ k) for X ~ Binomial(n, p).
fn binomial_tail(n: u64, p: f64, k: u64) -> f64 {
    let mut term = (1.0 - p).powi(n as i32); // P(X = 0)
    let mut below = 0.0;
    for j in 0..k {
        below += term;
        term *= (n - j) as f64 / (j + 1) as f64 * p / (1.0 - p);
    }
    (1.0 - below).max(0.0)
}

/// The most false alarms out of `n` a correct test at level α shows except with probability
/// under 1e-3: the smallest k with P(X ≥ k + 1) < 1e-3.
fn allowed_false_alarms(n: u64, alpha: f64) -> u64 {
    (0..=n)
        .find(|&k| binomial_tail(n, alpha, k + 1) < 1e-3)
        .unwrap()
}

#[test]
fn binomial_bound_is_what_the_tail_says() {
    // Binomial(20, 0.01): P(X ≥ 3) = 1.003e-3 (just above 1e-3), P(X ≥ 4) = 4.3e-5.
    assert!((binomial_tail(20, 0.01, 3) - 1.003e-3).abs() < 2e-6);
    assert!((binomial_tail(20, 0.01, 4) - 4.3e-5).abs() < 1e-6);
    assert_eq!(allowed_false_alarms(20, 0.01), 3);
}

#[test]
fn independent_renders_of_one_scene_are_not_flagged_beyond_alpha() {
    // 20 seed pairs at each sample count; a correct level-α test flags Binomial(20, α) of them.
    let pairs = 20u64;
    let allowed = allowed_false_alarms(pairs, ALPHA);
    let mut report = Vec::new();
    for spp in [32u64, 128, 512] {
        let mut flagged = 0;
        for pair in 0..pairs as u32 {
            let a = DiffImage::from_stats("A", &cornell(1000 + 2 * pair, spp));
            let b = DiffImage::from_stats("B", &cornell(1001 + 2 * pair, spp));
            let s = significance(&a, &b, ALPHA).unwrap();
            if s.different {
                flagged += 1;
                report.push(format!(
                    "{spp} spp pair {pair}: {:?} p_mean {:.2e} p_chi2 {:.2e} p_any {:.2e}",
                    s.reasons(),
                    s.p_mean,
                    s.p_chi2,
                    s.p_any
                ));
            }
        }
        eprintln!("{spp} spp: {flagged} of {pairs} pairs flagged (allowed {allowed})");
        assert!(
            flagged <= allowed,
            "{spp} spp: {flagged} of {pairs} independent pairs called different; at α = {ALPHA} \
             more than {allowed} happens with probability < 1e-3\n{}",
            report.join("\n")
        );
    }
}

#[test]
fn a_light_one_percent_brighter_is_flagged_at_the_computed_spp() {
    // The diffuse plane under a rectangular light (the light is behind the camera, so no pixel
    // sees it and the noise is the direct lighting's, not a light edge's).
    let setup = builtin::RectLightSetup::default();
    let brighter = builtin::RectLightSetup {
        radiance: setup.radiance * 1.01,
        ..setup
    };
    let nominal = prepare(builtin::plane_under_rect_light(&setup));
    let bright = prepare(builtin::plane_under_rect_light(&brighter));
    let settings = |seed| common::settings(SIZE, 2, seed);

    // Pilot: the per-sample variance of each pixel's luminance (the bound diff uses), summed.
    let n0 = 64u64;
    let pilot = DiffImage::from_stats(
        "pilot",
        &render(nominal, &settings(1), Estimator::default(), n0),
    );
    let w = pathlab::stats::LUMINANCE_WEIGHTS;
    let pixels = pilot.mean.len() as f64;
    let lum = |p: &[f32; 3]| (0..3).map(|c| w[c] as f64 * p[c] as f64).sum::<f64>();
    let per_sample_var: f64 = pilot
        .std_error
        .as_ref()
        .unwrap()
        .iter()
        .map(|se| lum(se).powi(2) * n0 as f64)
        .sum();
    let mean = pilot.mean.iter().map(lum).sum::<f64>() / pixels;
    // Expected shift of the mean difference: 1% of the mean; its standard error at n spp in
    // both images: sqrt(V (1 + 1.01²) / n) / P (the brighter image's variance is 1.01² times).
    let delta = 0.01 * mean;
    let z_test = normal_two_sided_quantile(ALPHA / 3.0); // the global test's level
    let z_power = normal_two_sided_quantile(2.0 * 0.01); // one-sided 99%
    let n = ((z_test + z_power) * (per_sample_var * (1.0 + 1.0201)).sqrt() / (pixels * delta))
        .powi(2)
        .ceil() as u64;
    eprintln!("pilot: mean {mean:.5}, 99% power needs {n} spp (z {z_test:.3} + {z_power:.3})");
    assert!(
        (64..=1 << 15).contains(&n),
        "the computed {n} spp is outside what this test budgets for"
    );

    let a = DiffImage::from_stats("A", &render(bright, &settings(2), Estimator::default(), n));
    let b = DiffImage::from_stats("B", &render(nominal, &settings(3), Estimator::default(), n));
    let s = significance(&a, &b, ALPHA).unwrap();
    eprintln!(
        "A − B = {:.6} ± {:.6} ({:+.3}%), z {:.2}; reasons {:?}",
        s.mean_diff,
        s.mean_diff_se,
        100.0 * s.mean_diff / s.mean_b,
        s.z_mean,
        s.reasons()
    );
    // Expected z of the mean difference: z_test + z_power = 2.94 + 2.33 = 5.26 (± 1, the noise).
    assert!(
        s.different,
        "a 1% brighter light was not detected at {n} spp: z {:.2}",
        s.z_mean
    );
    assert!(s.reasons().contains(&"global mean"));
    assert!(s.z_mean > 0.0, "A is the brighter one");
    // And the per-pixel tests alone would not see it: the shift is far below the pixel noise.
    assert!(
        s.flagged_count < s.tested / 10,
        "{} pixels flagged",
        s.flagged_count
    );
}

#[test]
fn a_single_wrong_pixel_is_flagged_and_located_in_the_map() {
    let dir = common::temp_dir("diff-pixel");
    let mut a = cornell(7, 64);
    let b = cornell(8, 64);
    let (x, y) = (11usize, 4usize);
    let i = y * SIZE as usize + x;
    for c in 0..3 {
        a.mean[i][c] += 0.5;
    }
    let pa = write(&dir, "a.exr", &a);
    let pb = write(&dir, "b.exr", &b);
    let map = dir.join("map.png");
    let args = pathlab::diff::cli::DiffArgs {
        a: pa,
        b: pb,
        alpha: ALPHA,
        map: Some(map.clone()),
        max_db: None,
        quiet: true,
    };
    let outcome = pathlab::diff::cli::run(&args).unwrap();
    assert_eq!(outcome.exit_code(), 1);
    let pathlab::diff::cli::Outcome::Tested(s, _) = outcome else {
        panic!("both files have error layers")
    };
    assert!(s.reasons().contains(&"worst pixel"), "{:?}", s.reasons());
    assert_eq!(s.worst, (x as u32, y as u32));
    assert!(s.flagged[i]);
    assert_eq!(s.flagged_count, 1, "only the wrong pixel is flagged");
    let png = image::open(&map).unwrap().to_rgb8();
    assert_eq!(png.dimensions(), (SIZE, SIZE));
    assert_eq!(
        png.get_pixel(x as u32, y as u32).0,
        [255, 0, 0],
        "saturated red: A brighter"
    );
    let saturated = png.pixels().filter(|p| p.0.contains(&255)).count();
    assert_eq!(saturated, s.flagged_count);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn cli_exit_status_is_0_same_1_different_2_error() {
    let dir = common::temp_dir("diff-cli");
    let a = cornell(21, 64);
    let b = cornell(22, 64);
    let mut wrong = a.clone();
    wrong.mean[3][1] += 1.0;
    let pa = write(&dir, "a.exr", &a);
    let pb = write(&dir, "b.exr", &b);
    let pw = write(&dir, "wrong.exr", &wrong);
    let small = write(&dir, "small.exr", &cornell_sized(8));
    let run = |args: &[&Path]| {
        let out = pathlab().arg("diff").args(args).output().unwrap();
        (
            out.status.code(),
            String::from_utf8_lossy(&out.stdout).into_owned(),
            String::from_utf8_lossy(&out.stderr).into_owned(),
        )
    };
    let (code, stdout, stderr) = run(&[&pa, &pb]);
    assert_eq!(code, Some(0), "{stdout}{stderr}");
    assert!(stdout.contains("no detectable difference"), "{stdout}");
    let (code, stdout, stderr) = run(&[&pw, &pb]);
    assert_eq!(code, Some(1), "{stdout}{stderr}");
    assert!(stdout.contains("DIFFERENT"), "{stdout}");
    // Another size: exit 2, both files named.
    let (code, _, stderr) = run(&[&pa, &small]);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(
        stderr.contains("a.exr") && stderr.contains("small.exr") && stderr.contains("16×16"),
        "{stderr}"
    );
    // A missing file: exit 2, named.
    let missing = dir.join("missing.exr");
    let (code, _, stderr) = run(&[&pa, &missing]);
    assert_eq!(code, Some(2));
    assert!(stderr.contains("missing.exr"), "{stderr}");
    // PNGs: no test possible, said so; the fidelity figure gates with --max-db.
    let png = dir.join("a.png");
    pathlab::output::write_png(&png, a.width, a.height, &a.mean, 0.0).unwrap();
    let (code, stdout, _) = run(&[&png, &pb]);
    assert_eq!(code, Some(0));
    assert!(
        stdout.contains("no significance test is possible"),
        "{stdout}"
    );
    assert!(stdout.contains("Khronos fidelity"), "{stdout}");
    let out = pathlab()
        .arg("diff")
        .args([&png, &pb])
        .args(["--max-db", "-200"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    // A bad --alpha is exit 2.
    let out = pathlab()
        .arg("diff")
        .args([&pa, &pb])
        .args(["--alpha", "1.5"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--alpha"));
    let _ = std::fs::remove_dir_all(&dir);
}

fn cornell_sized(size: u32) -> PixelStats {
    let p = prepare(builtin::cornell_box());
    render(p, &common::settings(size, 8, 5), Estimator::default(), 16)
}

#[test]
fn non_finite_pixels_are_refused_naming_the_file() {
    let mut a = DiffImage::from_stats("broken.exr", &cornell(31, 8));
    a.mean[17][0] = f32::NAN;
    let err = a.check().unwrap_err().to_string();
    assert!(
        err.contains("broken.exr") && err.contains("(1, 1)"),
        "{err}"
    );
}

#[test]
fn fidelity_metric_is_pixelmatch_yiq_over_35215() {
    use pathlab::diff::yiq_delta;
    // Black against white: only Y differs, by 255 · (0.29889531 + 0.58662247 + 0.11448223).
    let y = 255.0 * (0.298_895_31 + 0.586_622_47 + 0.114_482_23);
    assert!((yiq_delta([0; 3], [255; 3]) - 0.5053 * y * y).abs() < 1e-6);
    assert_eq!(yiq_delta([10, 20, 30], [10, 20, 30]), 0.0);
    // 35215 bounds every difference (pixelmatch's normalisation): corners of the RGB cube.
    let corners: Vec<[u8; 3]> = (0..8)
        .map(|k| [0, 1, 2].map(|c| if k >> c & 1 == 1 { 255 } else { 0 }))
        .collect();
    let largest = corners
        .iter()
        .flat_map(|&p| corners.iter().map(move |&q| yiq_delta(p, q)))
        .fold(0.0, f64::max);
    assert!(largest <= 35215.0 && largest > 35000.0, "{largest}");
    // One pixel of four black-vs-white: RMS = sqrt(35215² / 4) / 35215 = 0.5, -3.01 dB.
    let stats = |v: f32| PixelStats {
        width: 2,
        height: 2,
        n: 1,
        counts: None,
        mean: vec![[v, v, v], [0.0; 3], [0.0; 3], [0.0; 3]],
        variance: vec![[0.0; 3]; 4],
        std_error: vec![[f32::INFINITY; 3]; 4],
        luminance_mean: vec![0.0; 4],
        luminance_variance: vec![0.0; 4],
    };
    let a = DiffImage::from_stats("a", &stats(1.0));
    let b = DiffImage::from_stats("b", &stats(0.0));
    let m = pathlab::diff::plain_metrics(&a, &b).unwrap();
    let expected = (yiq_delta([0; 3], [255; 3]).powi(2) / 4.0).sqrt() / 35215.0;
    assert!((m.fidelity - expected).abs() < 1e-12);
    assert!((m.fidelity_db - 10.0 * expected.log10()).abs() < 1e-9);
    // RMSE of the luminance: one of 4 pixels off by 1 (grey, luminance 1): sqrt(1/4) = 0.5.
    assert!((m.rmse - 0.5).abs() < 1e-6);
    // Relative MSE against B = 0 there: (1/4) · 1 / (0 + 1e-4).
    assert!((m.rel_mse - 0.25 / 1e-4).abs() < 1e-2);
}

#[test]
fn normal_tail_and_quantile_agree() {
    assert!((normal_two_sided_p(normal_two_sided_quantile(0.01 / 3.0)) - 0.01 / 3.0).abs() < 1e-12);
}

// The error a user reads

/// 2×2 luminance image, n = 4: means 1, 2, 0, 4 and per-sample variances 4, 16, 0, 36, so the
/// standard errors are 1, 2, 0, 3.
fn synthetic() -> PixelStats {
    let lum = [1.0f32, 2.0, 0.0, 4.0];
    let var = [4.0f32, 16.0, 0.0, 36.0];
    PixelStats {
        width: 2,
        height: 2,
        n: 4,
        counts: None,
        mean: lum.iter().map(|&l| [l; 3]).collect(),
        variance: var.iter().map(|&v| [v; 3]).collect(),
        std_error: var.iter().map(|&v| [(v / 4.0).sqrt(); 3]).collect(),
        luminance_mean: lum.to_vec(),
        luminance_variance: var.to_vec(),
    }
}

#[test]
fn per_pixel_relative_error_is_the_hand_computation() {
    let s = synthetic();
    // ε = 1e-3 × the mean luminance 1.75.
    assert_eq!(RELATIVE_ERROR_EPSILON, 1e-3);
    let eps = 1e-3 * 1.75;
    let r = s.pixel_relative_errors();
    let expected = [1.0 / (1.0 + eps), 2.0 / (2.0 + eps), 0.0, 3.0 / (4.0 + eps)];
    for (got, want) in r.iter().zip(expected) {
        assert!((got - want).abs() < 1e-6, "{r:?} vs {expected:?}");
    }
    let e = s.error_summary();
    // Sorted: 0, 0.74967, 0.99825, 0.99913. Nearest rank: median the ⌈0.5·4⌉ = 2nd, p95 the
    // ⌈0.95·4⌉ = 4th.
    assert!((e.median - 3.0 / (4.0 + eps)).abs() < 1e-6, "{e:?}");
    assert!((e.p95 - 2.0 / (2.0 + eps)).abs() < 1e-6, "{e:?}");
    // RMS: sqrt(mean variance 14 / n 4) / mean 1.75.
    assert!(
        (e.rms - (14.0f64 / 4.0).sqrt() / 1.75).abs() < 1e-6,
        "{e:?}"
    );
}

#[test]
fn target_error_names_its_figure() {
    let t = parse_target("p95:1%").unwrap();
    assert_eq!((t.metric, t.value), (ErrorMetric::Quantile(0.95), 0.01));
    let t = parse_target("rms:0.5%").unwrap();
    assert_eq!(t.metric, ErrorMetric::Rms);
    assert!((t.value - 0.005).abs() < 1e-15);
    let t = parse_target("median:0.02").unwrap();
    assert_eq!((t.metric, t.value), (ErrorMetric::Quantile(0.5), 0.02));
    assert_eq!(parse_target("1%").unwrap().metric, ErrorMetric::DEFAULT);
    assert_eq!(ErrorMetric::DEFAULT, ErrorMetric::Quantile(0.95));
    let ErrorMetric::Quantile(q) = parse_target("p99.9:1%").unwrap().metric else {
        panic!("p99.9 is a quantile")
    };
    assert!((q - 0.999).abs() < 1e-12);
    for bad in [
        "p95:abc", "p200:1%", "p0:1%", "pxx:1%", "max:1%", "rms:", "p95:100%",
    ] {
        let err = parse_target(bad).unwrap_err().to_string();
        assert!(
            err.contains("--target-error") && err.contains(bad),
            "`{bad}`: {err}"
        );
    }
}

/// The `NN.NNN%` after `label` in `text`.
fn percent_after(text: &str, label: &str) -> f64 {
    let at = text
        .find(label)
        .unwrap_or_else(|| panic!("no `{label}` in {text}"))
        + label.len();
    let rest = text[at..].trim_start();
    let end = rest.find('%').unwrap();
    rest[..end].parse().unwrap()
}

#[test]
fn target_error_p95_stops_a_render_when_reached() {
    let dir = common::temp_dir("diff-target");
    let png = dir.join("t.png");
    let out = pathlab()
        .args([
            "render",
            "--width",
            "16",
            "--height",
            "16",
            "--target-error",
            "p95:25%",
        ])
        .args(["--spp", "65536", "-o"])
        .arg(&png)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(err.contains("stopped by the target error"), "{err}");
    assert!(
        err.contains("(p95: 95th percentile of the per-pixel relative error)"),
        "{err}"
    );
    let reached = percent_after(&err, "reached");
    let summary_p95 = percent_after(&err, "p95");
    assert!(reached <= 25.0, "{err}");
    assert_eq!(
        reached, summary_p95,
        "the summary's p95 is the figure the rule stopped on"
    );
    // Bad forms are refused naming the option.
    for bad in ["p95:abc", "p200:1%"] {
        let out = pathlab()
            .args(["render", "--width", "8", "--target-error", bad, "-o"])
            .arg(&png)
            .output()
            .unwrap();
        assert!(!out.status.success());
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("--target-error") && err.contains(bad), "{err}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
