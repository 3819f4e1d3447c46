//! `pathlab converge` and `render --target-error` through the binary: the files it writes, their
//! documented columns, and the clear refusals.

mod common;

use pathlab::converge::{allocation_bound, fit_slope, COLUMNS};
use pathlab::render::target::parse_target_error;
use std::path::PathBuf;
use std::process::Command;

fn pathlab() -> Command {
    Command::new(env!("CARGO_BIN_EXE_pathlab"))
}

fn tmp(name: &str) -> PathBuf {
    common::temp_path(&format!("converge-{name}"))
}

/// `pathlab converge` of the 16×16 box (depth 4, 2 replicas) for `budget` seconds with `extra`
/// options into `dir`; asserts it succeeded and returns its stdout.
fn converge(budget: &str, extra: &[&str], dir: &std::path::Path) -> String {
    let out = pathlab()
        .args([
            "converge", "--width", "16", "--height", "16", "--budget", budget,
        ])
        .args(["--replicas", "2", "--max-depth", "4"])
        .args(extra)
        .arg("-o")
        .arg(dir)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    stdout
}

/// `converge.csv` in `dir`: its header and its rows, split at the commas.
fn read_csv(dir: &std::path::Path) -> (Vec<String>, Vec<Vec<String>>) {
    let csv = std::fs::read_to_string(dir.join("converge.csv")).unwrap();
    let mut lines = csv.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    (header, rows)
}

#[test]
fn converge_writes_csv_json_and_plots_with_the_documented_columns() {
    let dir = tmp("run");
    let stdout = converge("4", &["--reference-spp", "64"], &dir);
    assert!(
        stdout.contains("no --reference given"),
        "says it renders its own reference: {stdout}"
    );
    assert!(dir.join("reference.exr").is_file());
    let reference = pathlab::output::read_exr(&dir.join("reference.exr")).unwrap();
    assert_eq!((reference.width, reference.height), (16, 16));

    // CSV: the documented header, one row per wave, spp doubling from 1 within each sampler.
    let (header, rows) = read_csv(&dir);
    assert_eq!(header, COLUMNS.to_vec());
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    assert!(rows.iter().all(|r| r.len() == COLUMNS.len()));
    for sampler in ["independent", "stratified", "sobol"] {
        let mine: Vec<&Vec<String>> = rows
            .iter()
            .filter(|r| r[col("sampler")] == sampler)
            .collect();
        assert!(mine.len() >= 3, "{sampler}: at least the waves 1, 2, 4 spp");
        for (i, r) in mine.iter().enumerate() {
            let spp: u64 = r[col("spp")].parse().unwrap();
            assert_eq!(spp, 1 << i, "{sampler}: spp doubles from 1");
            let wall: f64 = r[col("wall_seconds")].parse().unwrap();
            assert!(wall > 0.0);
            assert_eq!(r[col("estimator")], "path");
            assert_eq!(r[col("replicas")], "2");
            let method = &r[col("prediction_method")];
            let expected = match (sampler, spp) {
                ("independent", 1) => "none",
                ("independent", _) => "sample-variance",
                _ => "replica-spread",
            };
            assert_eq!(method, expected, "{sampler} at {spp} spp");
        }
        // The error falls with the samples: at 4 spp the RMSE is 1/√4 = 0.5 of 1 spp's for
        // independent samples (less for the others). Bound 0.8: the ratio's standard error from
        // 2 replicas × 256 pixels is a few percent, so 0.8 is far outside the noise, and a
        // render that kept only its first samples (ratio 1) fails.
        let rmse = |i: usize| -> f64 { mine[i][col("rmse")].parse().unwrap() };
        assert!(
            rmse(2) < 0.8 * rmse(0),
            "{sampler}: RMSE {} at 4 spp against {} at 1 spp",
            rmse(2),
            rmse(0)
        );
    }

    // JSON: the same rows and the fits.
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("converge.json")).unwrap()).unwrap();
    let waves = json["waves"].as_array().unwrap();
    assert_eq!(waves.len(), rows.len());
    for w in waves {
        for c in COLUMNS {
            assert!(w.get(c).is_some(), "JSON wave lacks `{c}`");
        }
    }
    assert_eq!(json["fits"].as_array().unwrap().len(), 3);
    assert_eq!(json["columns"].as_array().unwrap().len(), COLUMNS.len());
    // The allocation bound of the rendered reference: the box's relative variance differs
    // between pixels, so the bound is above 1 (and far below the 10× no path-traced box has).
    let bound = json["allocation_bound"]["path"].as_f64().unwrap();
    assert!(bound > 1.01 && bound < 10.0, "{bound}");
    assert!(stdout.contains("allocation bound (path)"), "{stdout}");

    // Plots: SVG with curves, PNG that decodes and is not blank.
    for stem in ["error_vs_seconds", "error_vs_spp"] {
        let svg = std::fs::read_to_string(dir.join(format!("{stem}.svg"))).unwrap();
        assert!(svg.starts_with("<svg"));
        // Each configuration: its curve and its legend sample, and its label as text.
        assert_eq!(svg.matches("<polyline").count(), 2 * 3);
        for sampler in ["independent", "stratified", "sobol"] {
            assert!(
                svg.contains(&format!(">\n{sampler}")),
                "{stem}: legend {sampler}"
            );
        }
        assert!(svg.contains("slope"));
        // The title names the scene and the size, not a path.
        assert!(
            svg.contains(">\ncornell-box (built-in) 16×16: relative RMSE against "),
            "{stem}: title"
        );
        let png = image::open(dir.join(format!("{stem}.png")))
            .unwrap()
            .to_rgb8();
        let background = image::Rgb([255u8, 255, 255]);
        let drawn = png.pixels().filter(|p| **p != background).count();
        assert!(drawn > 2000, "{stem}.png has {drawn} drawn pixels");
        // The first curve's colour (blue) is present.
        assert!(png.pixels().any(|p| p.0 == [0, 114, 178]));
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn converge_compares_strategies_against_one_reference_per_integrator() {
    let dir = tmp("strategies");
    let out = pathlab()
        .args([
            "converge",
            "--width",
            "16",
            "--height",
            "16",
            "--budget",
            "6",
            "--reference-spp",
            "256",
            "--replicas",
            "2",
            "--sampler",
            "independent",
            "--estimator",
            "direct/uniform,direct/light-area,irradiance/cosine",
            "-o",
        ])
        .arg(&dir)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // One reference per integrator, none for the path tracer.
    assert!(dir.join("reference-direct.exr").is_file());
    assert!(dir.join("reference-irradiance.exr").is_file());
    assert!(!dir.join("reference.exr").exists());

    let (header, rows) = read_csv(&dir);
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let of = |e: &str| -> Vec<&Vec<String>> {
        rows.iter().filter(|r| r[col("estimator")] == e).collect()
    };
    for e in ["direct/uniform", "direct/light-area", "irradiance/cosine"] {
        assert!(of(e).len() >= 3, "{e}: at least the waves 1, 2, 4 spp");
    }
    // GPU seconds: present where the adapter has timestamp queries (how long is a benchmark's
    // business, not a test's).
    let timestamps = common::ctx().timestamps;
    for r in &rows {
        let gpu = &r[col("gpu_seconds")];
        if timestamps {
            let gpu: f64 = gpu.parse().unwrap();
            assert!(gpu.is_finite() && gpu > 0.0, "gpu {gpu} s");
        } else {
            assert!(gpu.is_empty(), "no timestamps, no GPU seconds: {gpu}");
        }
    }
    // At equal spp, light sampling beats uniform hemisphere sampling by far (variance ratio
    // ~1000 on the Cornell box): its relative MSE is at least 10× smaller at 4 spp.
    let rel_mse_at = |e: &str, spp: &str| -> f64 {
        of(e)
            .iter()
            .find(|r| r[col("spp")] == spp)
            .unwrap_or_else(|| panic!("{e} has a {spp}-spp wave"))[col("rel_mse")]
        .parse()
        .unwrap()
    };
    let (uniform, light) = (
        rel_mse_at("direct/uniform", "4"),
        rel_mse_at("direct/light-area", "4"),
    );
    assert!(
        uniform > 10.0 * light,
        "uniform {uniform} vs light-area {light}"
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("converge.json")).unwrap()).unwrap();
    assert_eq!(json["fits"].as_array().unwrap().len(), 3);
    assert_eq!(json["estimators"].as_array().unwrap().len(), 3);

    // A reference file cannot serve two integrators.
    let out = pathlab()
        .args([
            "converge",
            "--estimator",
            "path,direct/light-area",
            "--reference",
        ])
        .arg(dir.join("reference-direct.exr"))
        .arg("-o")
        .arg(tmp("two-integrators"))
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("one integrator"), "{err}");
    // A reference of another integrator is refused (the EXR says which rendered it).
    let out = pathlab()
        .args([
            "converge",
            "--estimator",
            "path",
            "--width",
            "16",
            "--height",
            "16",
        ])
        .arg("--reference")
        .arg(dir.join("reference-direct.exr"))
        .arg("-o")
        .arg(tmp("wrong-integrator"))
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("rendered with the direct/mis-power estimator"),
        "{err}"
    );
    // A biased strategy has no convergence rate to measure.
    let out = pathlab()
        .args(["converge", "--estimator", "direct/light-centre"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("biased"), "{err}");
    // A nonsense combination is refused with the integrator's own message.
    let out = pathlab()
        .args(["converge", "--estimator", "direct/cv"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--estimator direct/cv"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn converge_refuses_other_estimators_and_mismatched_references() {
    let out = pathlab()
        .args(["converge", "--estimator", "bdpt"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--estimator bdpt") && err.contains("path"),
        "{err}"
    );

    let missing = tmp("missing").join("nope.exr");
    let out = pathlab()
        .args(["converge", "--width", "8", "--height", "8", "--reference"])
        .arg(&missing)
        .arg("-o")
        .arg(tmp("missing-out"))
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("nope.exr"), "{err}");

    // The grid sampler ignores the seed: replicas would be identical. Refused before any file.
    let grid_out = tmp("grid-out");
    let out = pathlab()
        .args([
            "converge",
            "--width",
            "8",
            "--height",
            "8",
            "--sampler",
            "grid",
            "-o",
        ])
        .arg(&grid_out)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--sampler grid") && err.contains("replica"),
        "{err}"
    );
    assert!(!grid_out.exists());
}

#[test]
fn target_error_stops_at_the_target_or_the_limit() {
    let dir = tmp("target");
    std::fs::create_dir_all(&dir).unwrap();
    let png = dir.join("t.png");
    // 16×16 Cornell box: the relative standard error is about 2.6/√n, so 60% needs ~20 spp.
    let out = pathlab()
        .args([
            "render",
            "--width",
            "16",
            "--height",
            "16",
            "--target-error",
            "rms:60%",
            "--spp",
            "4096",
            "-o",
        ])
        .arg(&png)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(
        err.contains("target error 60.000%") && err.contains("stopped by the target error"),
        "{err}"
    );
    // The spp limit comes first.
    let out = pathlab()
        .args([
            "render",
            "--width",
            "16",
            "--height",
            "16",
            "--target-error",
            "0.001",
            "--spp",
            "8",
            "-o",
        ])
        .arg(&png)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(err.contains("stopped by the --spp limit"), "{err}");
    assert!(err.contains(": 8 spp"), "{err}");
    // Dependent samplers are refused.
    let out = pathlab()
        .args(["render", "--target-error", "1%", "--sampler", "sobol", "-o"])
        .arg(&png)
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--target-error needs independent samples"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn target_error_parses_percentages_and_fractions() {
    assert!((parse_target_error("1%").unwrap() - 0.01).abs() < 1e-15);
    assert!((parse_target_error("0.01").unwrap() - 0.01).abs() < 1e-15);
    assert!((parse_target_error(" 2.5 % ").unwrap() - 0.025).abs() < 1e-15);
    for bad in ["", "abc", "0", "-1%", "100%", "1.5"] {
        assert!(parse_target_error(bad).is_err(), "`{bad}` must be refused");
    }
}

#[test]
fn the_allocation_bound_is_the_gain_of_samples_in_proportion_to_the_noise() {
    // Equal relative variances: nothing to gain.
    assert!((allocation_bound(&[2.0; 8]).unwrap() - 1.0).abs() < 1e-12);
    // One pixel of four with all the variance: mean(a) = 1, mean(√a) = 1/2, gain 4 (uniform:
    // Σ a / n = 4 / n with n = N/4 each; all N samples on that pixel: 4 / N, 4 times less).
    assert!((allocation_bound(&[0.0, 0.0, 0.0, 4.0]).unwrap() - 4.0).abs() < 1e-12);
    // Variances 1 and 9 on half the pixels each: mean 5, mean root 2, gain 1.25.
    assert!((allocation_bound(&[1.0, 9.0]).unwrap() - 1.25).abs() < 1e-12);
    assert!(allocation_bound(&[0.0; 3]).is_none());
}

#[test]
fn slope_fit_recovers_a_power_law() {
    let pts: Vec<(f64, f64)> = (0..8)
        .map(|k| {
            let n = (1u64 << k) as f64;
            (n, 3.0 * n.powf(-0.5))
        })
        .collect();
    assert!((fit_slope(&pts).unwrap() + 0.5).abs() < 1e-12);
    assert!(fit_slope(&pts[..1]).is_none());
    assert!(fit_slope(&[(1.0, 1.0), (1.0, 2.0)]).is_none());
}

/// The RMSE column of `dir/converge.csv` for `sampler`, wave by wave.
fn rmse_column(dir: &std::path::Path, sampler: &str) -> Vec<String> {
    let (header, rows) = read_csv(dir);
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    rows.into_iter()
        .filter(|r| r[col("sampler")] == sampler)
        .map(|r| r[col("rmse")].clone())
        .collect()
}

/// `converge --reference` reads a reference instead of rendering one: against the reference a
/// first study wrote, a second study of the same configuration measures the same errors (same
/// seeds, same reference, to its f32 rounding in the file); the lhs and fixed samplers run (replica-spread predictions;
/// lhs's error falling with spp); and a reference of another size is refused, naming both sizes.
#[test]
fn converge_reuses_a_reference_runs_lhs_and_fixed_and_refuses_a_wrong_size() {
    let first = tmp("reuse-first");
    let stdout = converge(
        "2",
        &["--reference-spp", "64", "--sampler", "lhs,fixed"],
        &first,
    );
    assert!(stdout.contains("no --reference given"), "{stdout}");
    // fixed: one sequence for every pixel, so its image error is that of one draw per replica
    // and need not fall between 1 and 4 spp (it rose from 0.53 to 0.58 in one run); lhs's falls.
    for sampler in ["lhs", "fixed"] {
        let rmse: Vec<f64> = rmse_column(&first, sampler)
            .iter()
            .map(|x| x.parse().unwrap())
            .collect();
        assert!(rmse.len() >= 3, "{sampler}: waves 1, 2, 4 spp at least");
        assert!(
            sampler == "fixed" || rmse[2] < 0.8 * rmse[0],
            "{sampler}: RMSE {} at 4 spp against {} at 1 spp",
            rmse[2],
            rmse[0]
        );
    }
    let csv = std::fs::read_to_string(first.join("converge.csv")).unwrap();
    assert!(
        csv.lines().skip(1).all(|l| l.contains(",replica-spread,")),
        "{csv}"
    );

    let second = tmp("reuse-second");
    let reference = first.join("reference.exr");
    let reference_arg = reference.display().to_string();
    let stdout = converge(
        "2",
        &["--sampler", "lhs", "--reference", &reference_arg],
        &second,
    );
    assert!(!stdout.contains("no --reference given"), "{stdout}");
    assert!(
        !second.join("reference.exr").exists(),
        "rendered a reference anyway"
    );
    let (a, b) = (rmse_column(&first, "lhs"), rmse_column(&second, "lhs"));
    let n = a.len().min(b.len());
    assert!(n >= 3);
    // Equal to the f32 rounding of the reference the EXR stores (1e-6 relative here); another
    // reference of 64 spp would move them by its own noise, far more than 1e-4.
    for (x, y) in a[..n].iter().zip(&b[..n]) {
        let (x, y): (f64, f64) = (x.parse().unwrap(), y.parse().unwrap());
        assert!(
            (x - y).abs() <= 1e-4 * x,
            "RMSE {x} in the first study, {y} against its reference read back"
        );
    }

    let out = pathlab()
        .args(["converge", "--width", "8", "--height", "8", "--reference"])
        .arg(&reference)
        .arg("-o")
        .arg(tmp("reuse-wrong-size"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("is 16×16, but the study renders 8×8 (give --width 16 --height 16)"),
        "{err}"
    );
    assert!(!tmp("reuse-wrong-size").join("converge.csv").exists());
    let _ = std::fs::remove_dir_all(&first);
    let _ = std::fs::remove_dir_all(&second);
}

/// An adaptive study: waves of equal spp run side by side (uniform sampling's 16-spp wave, then
/// the adaptive render's first, rather than all of one configuration's waves before the
/// other's), and every spp both reached gets a gain line whose figures are the CSV's own
/// ratios: uniform rel_mse over adaptive rel_mse at equal spp, times the seconds' ratio by time.
#[test]
fn an_adaptive_study_alternates_its_configurations_and_reports_gains_from_its_rows() {
    let dir = tmp("adaptive");
    let stdout = converge(
        "8",
        &[
            "--reference-spp",
            "256",
            "--sampler",
            "independent",
            "--adaptive",
            "none,pilot",
        ],
        &dir,
    );
    let line_of = |label: &str, spp: u64| {
        stdout
            .lines()
            .position(|l| {
                let f: Vec<&str> = l.split_whitespace().collect();
                f.len() > 3 && f[0] == label && f[2] == spp.to_string() && f[3] == "spp"
            })
            .unwrap_or_else(|| panic!("no {label} {spp} spp line in\n{stdout}"))
    };
    for spp in [16, 32] {
        assert_eq!(
            line_of("independent", spp) + 1,
            line_of("independent+adaptive-pilot", spp),
            "waves of equal spp side by side:\n{stdout}"
        );
    }

    let (header, rows) = read_csv(&dir);
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let row = |sampler: &str, spp: u64| {
        rows.iter()
            .find(|r| r[col("sampler")] == sampler && r[col("spp")] == spp.to_string())
    };
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("converge.json")).unwrap()).unwrap();
    let gains = json["gains"].as_array().unwrap();
    // Exactly the adaptive rows uniform sampling also reached.
    let both: Vec<u64> = rows
        .iter()
        .filter(|r| r[col("sampler")] == "independent+adaptive-pilot")
        .map(|r| r[col("spp")].parse().unwrap())
        .filter(|&spp| row("independent", spp).is_some())
        .collect();
    assert!(!both.is_empty(), "{stdout}");
    assert_eq!(gains.len(), both.len());
    let f = |r: &Vec<String>, c: &str| -> f64 { r[col(c)].parse().unwrap() };
    for (g, &spp) in gains.iter().zip(&both) {
        assert_eq!(g["spp"].as_u64(), Some(spp));
        assert_eq!(g["sampler"], "independent+adaptive-pilot");
        assert_eq!(g["against"], "independent");
        let (a, u) = (
            row("independent+adaptive-pilot", spp).unwrap(),
            row("independent", spp).unwrap(),
        );
        let equal = f(u, "rel_mse") / f(a, "rel_mse");
        let by_wall = equal * f(u, "wall_seconds") / f(a, "wall_seconds");
        let close = |x: f64, y: f64| (x - y).abs() <= 1e-9 * y.abs();
        assert!(close(g["equal_spp"].as_f64().unwrap(), equal), "{g}");
        assert!(close(g["by_wall"].as_f64().unwrap(), by_wall), "{g}");
        assert!(
            stdout.contains(&format!("{spp:>6} spp: gain {equal:.2}\u{d7} at equal spp")),
            "{stdout}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
