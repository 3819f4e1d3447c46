//! `pathlab figures --quick` end to end through the binary: every file, the table's columns and
//! rows, and the comparisons that must hold statistically. On the Vulkan adapter (lavapipe in
//! CI); about 30 s there.
//!
//! The quick run is 32 × 32 pixels with 256-spp references, seed 1 (references seed
//! 1 + 0x5EED): fixed seeds, so each run is reproducible; the margins below are stated in
//! standard errors of the quantities compared.

mod common;

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;

fn out_dir() -> PathBuf {
    common::temp_path("figures")
}

/// The rows of figures.csv as column → value maps, after checking the header.
fn read_table(path: &Path) -> Vec<HashMap<String, String>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header, pathlab::figures::COLUMNS);
    lines
        .map(|l| {
            let cells: Vec<&str> = l.split(',').collect();
            assert_eq!(cells.len(), header.len(), "row {l}");
            header
                .iter()
                .zip(cells)
                .map(|(h, c)| (h.to_string(), c.to_string()))
                .collect()
        })
        .collect()
}

fn num(row: &HashMap<String, String>, col: &str) -> f64 {
    row[col]
        .parse()
        .unwrap_or_else(|_| panic!("{col} = {}", row[col]))
}

#[test]
fn figures_quick_writes_every_image_and_a_table_whose_comparisons_hold() {
    let dir = out_dir();
    let out = Command::new(env!("CARGO_BIN_EXE_pathlab"))
        .args(["figures", "--quick"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("reference for irradiance"), "{stdout}");

    // One row per configuration, in the documented order.
    let rows = read_table(&dir.join("figures.csv"));
    let configs: Vec<(String, String)> = rows
        .iter()
        .map(|r| (r["figure"].clone(), r["configuration"].clone()))
        .collect();
    let want: Vec<(&str, &str)> = vec![
        ("irradiance", "uniform"),
        ("irradiance", "cosine"),
        ("irradiance", "light-area"),
        ("shadow-ray-centre", "centre (biased)"),
        ("shadow-ray-centre", "random"),
        ("shadow-rays-16", "grid"),
        ("shadow-rays-16", "stratified"),
        ("area-light-spp", "1 spp"),
        ("area-light-spp", "9 spp"),
        ("area-light-spp", "36 spp"),
        ("samplers", "stratified"),
        ("samplers", "sobol"),
        ("samplers", "fixed"),
        ("samplers", "independent"),
    ];
    let want: Vec<(String, String)> = want
        .into_iter()
        .map(|(a, b)| (a.to_string(), b.to_string()))
        .collect();
    assert_eq!(configs, want);

    // Every file: a PNG per configuration and per figure, the references, the tables.
    let slug = |s: &str| {
        s.replace(" (biased)", "-biased")
            .replace(' ', "-")
            .to_lowercase()
    };
    let mut files: Vec<String> = want
        .iter()
        .map(|(f, c)| format!("{f}-{}.png", slug(c)))
        .collect();
    for f in [
        "irradiance",
        "shadow-ray-centre",
        "shadow-rays-16",
        "area-light-spp",
        "samplers",
    ] {
        files.push(format!("{f}.png"));
    }
    for g in ["irradiance", "direct", "path"] {
        files.push(format!("reference-{g}.png"));
    }
    for f in &files {
        let img = image::open(dir.join(f))
            .unwrap_or_else(|e| panic!("{f}: {e}"))
            .to_rgb8();
        assert!(img.pixels().any(|p| p.0 != [0, 0, 0]), "{f} is all black");
    }
    assert_eq!(
        image::open(dir.join("irradiance-uniform.png"))
            .unwrap()
            .to_rgb8()
            .dimensions(),
        (32, 32)
    );
    let strip = image::open(dir.join("samplers.png")).unwrap().to_rgb8();
    assert!(
        strip.width() >= 5 * 32,
        "the strip holds 4 configurations and the reference"
    );
    let md = std::fs::read_to_string(dir.join("figures.md")).unwrap();
    assert!(md.contains(&format!("| {} |", pathlab::figures::COLUMNS.join(" | "))));
    assert_eq!(md.matches("\n| irradiance |").count(), 3);
    let listed: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        listed.len(),
        files.len() + 2,
        "no other (temporary) files: {listed:?}"
    );

    let get = |f: &str, c: &str| {
        rows.iter()
            .find(|r| r["figure"] == f && r["configuration"] == c)
            .unwrap()
    };
    for r in &rows {
        assert!(num(r, "wall_seconds") > 0.0 && num(r, "cpu_seconds") >= 0.0);
        assert!(num(r, "rmse") > 0.0, "{r:?}");
    }

    // Irradiance at equal spp: light sampling beats cosine beats uniform. Measured at this size
    // the MSE ratios are about 100 and 2; each MSE is a mean over 1024 pixels of independent
    // errors, so its relative standard error is about √(2/1024) ≈ 4%: the ordering is tens of
    // standard errors clear.
    let rmse = |f, c| num(get(f, c), "rmse");
    assert!(rmse("irradiance", "light-area") < rmse("irradiance", "cosine"));
    assert!(rmse("irradiance", "cosine") < rmse("irradiance", "uniform"));

    // Plain Monte Carlo: RMSE falls as 1/√spp, so 36 spp is about 6 times better than 1 spp
    // (less at this size, where the 256-spp reference's own noise is subtracted). Required: at
    // least 3 times, and 9 spp in between.
    let (a1, a9, a36) = (
        rmse("area-light-spp", "1 spp"),
        rmse("area-light-spp", "9 spp"),
        rmse("area-light-spp", "36 spp"),
    );
    assert!(a36 < a9 && a9 < a1 && a1 > 3.0 * a36, "{a1} {a9} {a36}");

    // The fixed sequence gives every pixel the same samples, so neighbouring errors are
    // strongly correlated; independent samples give r ≈ 0 with standard error 1/√(32·31) ≈
    // 0.032 (errors of neighbours are independent). Required: fixed > 0.5, independent within
    // 4 standard errors of 0 (0.13) plus 0.05 for the correlated reference noise and edges.
    let corr = |c| num(get("samplers", c), "error_correlation");
    assert!(corr("fixed") > 0.5, "fixed: r = {}", corr("fixed"));
    assert!(
        corr("independent").abs() < 0.18,
        "independent: r = {}",
        corr("independent")
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn figures_refuses_bad_options_without_writing() {
    let dir = out_dir().with_extension("bad");
    let out = Command::new(env!("CARGO_BIN_EXE_pathlab"))
        .args(["figures", "--width", "0"])
        .arg(&dir)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--width 0"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(!dir.exists(), "nothing may be written for bad input");
    // OUTDIR an existing file.
    let file = std::env::temp_dir().join(format!("pathlab-figures-file-{}", std::process::id()));
    std::fs::write(&file, "x").unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_pathlab"))
        .args(["figures", "--quick"])
        .arg(&file)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("not a directory"));
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "x");
    let _ = std::fs::remove_file(&file);
}
