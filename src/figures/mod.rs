//! `pathlab figures OUTDIR`: the lecture's comparisons of estimators and sample placements
//! (slides 12–13), regenerated as images and one table.
//!
//! # The comparisons
//! | figure | scene | configurations |
//! |---|---|---|
//! | `irradiance` | soft shadow | irradiance by uniform hemisphere, cosine and light-area sampling, 16 spp each |
//! | `shadow-ray-centre` | soft shadow | direct light with 1 shadow ray at the light's centre (`light-centre`, biased) vs at a uniform random point (`light-rect`), 1 spp |
//! | `shadow-rays-16` | soft shadow | 16 shadow rays on a regular 4 × 4 grid over the light (`light-rect`, `grid` sampler) vs stratified random (`light-rect`, `stratified`), 16 spp |
//! | `area-light-spp` | soft shadow | direct light by light-area sampling at 1, 9 and 36 spp |
//! | `samplers` | Cornell box | the path tracer (max depth 8) with the stratified, sobol, fixed and independent samplers at 10 paths per pixel |
//!
//! One sample per pixel is one camera ray and, for direct light and irradiance, one sample of
//! the incident light (so "16 shadow rays" is 16 spp). The soft-shadow scene is
//! [`crate::scene::builtin::soft_shadow`].
//!
//! # References
//! Each scene and estimator group (irradiance on the soft shadow, direct light on the soft
//! shadow, path tracing in the Cornell box) gets one reference: a long render with the
//! independent sampler, light-area sampling (the path tracer for the Cornell box), seed
//! `seed + 0x5EED` (never a configuration's seed) and `reference_spp` samples per pixel. It is
//! rendered once and shared by every figure of its group, written as `reference-<group>.png`,
//! and described in `figures.md`.
//!
//! # Measurements
//! Errors are of the per-pixel luminance against the group's reference, computed as in
//! `converge` ([`crate::converge`]): `mse` = mean over pixels of (x − ref)² minus the reference's
//! own variance of the mean, `rmse` its root, `rel_mse` mean of (x − ref)² / (ref² + 10⁻⁴).
//! Seconds are of the render alone (the kernel's compile is paid by a warm-up render first):
//! `wall_seconds` by the clock, `cpu_seconds` the process CPU time (every thread, lavapipe's
//! included; not GPU time). `efficiency` = 1 / (`mse` · `wall_seconds`), the lecture's
//! 1 / (V · T), NaN where `mse` ≤ 0 (an error below the reference's own, not resolved; use a
//! longer reference). `error_correlation` is the Pearson correlation of the errors x − ref of
//! horizontally neighbouring pixels: near 0 for independent noise, near 1 when every pixel
//! makes the same error (the fixed sequence). The deterministic configurations (grid, centre)
//! have no variance: their whole error is bias.
//!
//! # Files
//! `<figure>-<configuration>.png` per configuration, `<figure>.png` (the configurations and the
//! reference side by side, labelled), `reference-<group>.png`, `figures.csv` and `figures.md`.
//! Every file is written to a temporary name and renamed.

pub mod cli;

use crate::converge::{image_error, reference_from_stats, Reference};
use crate::gpu::GpuContext;
use crate::integrator::{Estimator, Integrator, Strategy};
use crate::output::{self, encode_srgb8};
use crate::plot::{draw_text, text_width};
use crate::render::{PreparedScene, RenderSettings, Renderer, Stop};
use crate::sampler::SamplerKind;
use crate::scene::builtin;
use crate::stats::PixelStats;
use crate::timing::Stopwatch;
use anyhow::{bail, Context, Result};
use image::{Rgb, RgbImage};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The table's columns, in order (`figures.csv`, `figures.md`).
pub const COLUMNS: [&str; 11] = [
    "figure",
    "configuration",
    "estimator",
    "sampler",
    "spp",
    "wall_seconds",
    "cpu_seconds",
    "rmse",
    "rel_mse",
    "efficiency",
    "error_correlation",
];

/// Offset of the references' seed from the configurations' seed.
pub const REFERENCE_SEED_OFFSET: u32 = 0x5EED;

/// How the figures are rendered.
#[derive(Clone, Debug)]
pub struct FiguresOptions {
    /// Width and height of every image (square).
    pub size: u32,
    /// Samples per pixel of each group's reference.
    pub reference_spp: u64,
    /// Seed of every configuration; the references use `seed + 0x5EED`.
    pub seed: u32,
    pub out_dir: PathBuf,
}

impl FiguresOptions {
    /// The defaults: 128 × 128, 1024-spp references, seed 1 (a few minutes on lavapipe).
    pub fn new(out_dir: PathBuf) -> Self {
        FiguresOptions {
            size: 128,
            reference_spp: 1024,
            seed: 1,
            out_dir,
        }
    }

    /// `--quick`: 32 × 32 and 256-spp references, for tests.
    pub fn quick(out_dir: PathBuf) -> Self {
        FiguresOptions {
            size: 32,
            reference_spp: 256,
            ..Self::new(out_dir)
        }
    }
}

/// One row of the table.
#[derive(Clone, Debug)]
pub struct Row {
    pub figure: String,
    pub configuration: String,
    pub estimator: String,
    pub sampler: String,
    pub spp: u64,
    pub wall_seconds: f64,
    pub cpu_seconds: f64,
    pub rmse: f64,
    pub mse: f64,
    pub rel_mse: f64,
    pub efficiency: f64,
    pub error_correlation: f64,
}

/// What `run` produced.
#[derive(Clone, Debug)]
pub struct FiguresResult {
    pub rows: Vec<Row>,
    /// Every file written, in order.
    pub files: Vec<PathBuf>,
}

// ---------------------------------------------------------------------------------------------
// The comparisons, as data
// ---------------------------------------------------------------------------------------------

/// A scene with one estimator: the unit that shares a reference.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Group {
    Irradiance,
    Direct,
    Path,
}

impl Group {
    fn name(self) -> &'static str {
        match self {
            Group::Irradiance => "irradiance",
            Group::Direct => "direct",
            Group::Path => "path",
        }
    }

    fn reference_estimator(self) -> Estimator {
        match self {
            Group::Irradiance => est(Integrator::Irradiance, Strategy::LightArea),
            Group::Direct => est(Integrator::Direct, Strategy::LightArea),
            Group::Path => Estimator::default(),
        }
    }

    /// Exposure of the PNGs: irradiance (about 2.5 under the light) is not a radiance, so it is
    /// shown two stops down.
    fn exposure(self) -> f32 {
        match self {
            Group::Irradiance => -2.0,
            _ => 0.0,
        }
    }

    fn max_depth(self) -> u32 {
        match self {
            Group::Path => 8,
            _ => 2,
        }
    }
}

fn est(integrator: Integrator, strategy: Strategy) -> Estimator {
    Estimator {
        integrator,
        strategy,
    }
}

struct Config {
    label: &'static str,
    estimator: Estimator,
    sampler: SamplerKind,
    spp: u64,
}

struct Figure {
    name: &'static str,
    title: &'static str,
    group: Group,
    configs: Vec<Config>,
}

fn config(label: &'static str, estimator: Estimator, sampler: SamplerKind, spp: u64) -> Config {
    Config {
        label,
        estimator,
        sampler,
        spp,
    }
}

/// The lecture's comparisons (see the module documentation).
fn figures() -> Vec<Figure> {
    use SamplerKind::*;
    let irr = |s| est(Integrator::Irradiance, s);
    let direct = |s| est(Integrator::Direct, s);
    vec![
        Figure {
            name: "irradiance",
            title: "Irradiance, 16 spp",
            group: Group::Irradiance,
            configs: vec![
                config("uniform", irr(Strategy::Uniform), Independent, 16),
                config("cosine", irr(Strategy::Cosine), Independent, 16),
                config("light-area", irr(Strategy::LightArea), Independent, 16),
            ],
        },
        Figure {
            name: "shadow-ray-centre",
            title: "1 shadow ray: light centre vs random point",
            group: Group::Direct,
            configs: vec![
                config(
                    "centre (biased)",
                    direct(Strategy::LightCentre),
                    Independent,
                    1,
                ),
                config("random", direct(Strategy::LightRect), Independent, 1),
            ],
        },
        Figure {
            name: "shadow-rays-16",
            title: "16 shadow rays: grid vs stratified random",
            group: Group::Direct,
            configs: vec![
                config("grid", direct(Strategy::LightRect), Grid, 16),
                config("stratified", direct(Strategy::LightRect), Stratified, 16),
            ],
        },
        Figure {
            name: "area-light-spp",
            title: "Area light: 1, 9, 36 spp",
            group: Group::Direct,
            configs: vec![
                config("1 spp", direct(Strategy::LightArea), Independent, 1),
                config("9 spp", direct(Strategy::LightArea), Independent, 9),
                config("36 spp", direct(Strategy::LightArea), Independent, 36),
            ],
        },
        Figure {
            name: "samplers",
            title: "Path tracing, 10 paths per pixel",
            group: Group::Path,
            configs: vec![
                config("stratified", Estimator::default(), Stratified, 10),
                config("sobol", Estimator::default(), Sobol, 10),
                config("fixed", Estimator::default(), Fixed, 10),
                config("independent", Estimator::default(), Independent, 10),
            ],
        },
    ]
}

/// `label` as a file-name part: lower case, runs of other characters as one `-`.
fn slug(label: &str) -> String {
    let mut s = String::new();
    for c in label.chars() {
        if c.is_ascii_alphanumeric() {
            s.push(c.to_ascii_lowercase());
        } else if !s.ends_with('-') {
            s.push('-');
        }
    }
    s.trim_matches('-').to_string()
}

// ---------------------------------------------------------------------------------------------
// Rendering and measuring
// ---------------------------------------------------------------------------------------------

struct Rendered {
    stats: PixelStats,
    wall: f64,
    cpu: f64,
}

fn render(p: &PreparedScene, group: Group, c: &Config, size: u32, seed: u32) -> Result<Rendered> {
    let (estimator, sampler, spp) = (c.estimator, c.sampler, c.spp);
    let camera = p.scene.camera(None)?;
    let settings = RenderSettings {
        width: size,
        height: size,
        max_depth: group.max_depth(),
        seed,
        sampler,
        ..Default::default()
    };
    let stop = |n| Stop {
        spp: Some(n),
        time: None,
    };
    // Warm-up: lavapipe finishes a kernel's compile at its first real dispatch; keep that out of
    // the measured seconds.
    Renderer::with_estimator(p, &camera, &settings, estimator)?.render(stop(1), |_| {})?;
    let mut r = Renderer::with_estimator(p, &camera, &settings, estimator)?;
    let clock = Stopwatch::start();
    r.render(stop(spp), |_| {})?;
    let wall = clock.wall();
    let cpu = clock.cpu().unwrap_or(f64::NAN);
    Ok(Rendered {
        stats: r.sums()?.stats(),
        wall,
        cpu,
    })
}

/// Pearson correlation of the luminance errors of horizontally neighbouring pixels.
fn neighbour_error_correlation(image: &PixelStats, reference: &Reference) -> f64 {
    let w = image.width as usize;
    let err: Vec<f64> = image
        .luminance_mean
        .iter()
        .zip(&reference.luminance)
        .map(|(&x, &r)| x as f64 - r)
        .collect();
    let (mut a, mut b) = (Vec::new(), Vec::new());
    for row in err.chunks(w) {
        for pair in row.windows(2) {
            a.push(pair[0]);
            b.push(pair[1]);
        }
    }
    let n = a.len() as f64;
    if n < 2.0 {
        return f64::NAN;
    }
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(&b) {
        sab += (x - ma) * (y - mb);
        saa += (x - ma).powi(2);
        sbb += (y - mb).powi(2);
    }
    sab / (saa * sbb).sqrt()
}

// ---------------------------------------------------------------------------------------------
// Images
// ---------------------------------------------------------------------------------------------

/// The image tone mapped to 8-bit sRGB, as the PNG writer does.
fn tone_mapped(stats: &PixelStats, exposure: f32) -> RgbImage {
    let scale = exposure.exp2();
    RgbImage::from_fn(stats.width, stats.height, |x, y| {
        let px = stats.mean[(y * stats.width + x) as usize];
        Rgb(px.map(|v| encode_srgb8(if v.is_finite() { v * scale } else { 0.0 })))
    })
}

const STRIP_GAP: u32 = 8;
const STRIP_TITLE: u32 = 30;
const STRIP_LABEL: u32 = 34;
const STRIP_BACKGROUND: [u8; 3] = [255, 255, 255];
const STRIP_INK: [u8; 3] = [0, 0, 0];
/// Text sizes (pixels per em) of the strip's title and of its tiles' labels.
const STRIP_TITLE_SIZE: f64 = 16.0;
const STRIP_LABEL_SIZE: f64 = 12.0;

/// Tiles side by side under a title, each with two label lines above it.
fn strip(title: &str, tiles: &[(RgbImage, String, String)]) -> RgbImage {
    let tw = tiles.iter().map(|t| t.0.width()).max().unwrap_or(1);
    let th = tiles.iter().map(|t| t.0.height()).max().unwrap_or(1);
    // Labels must fit the tile's width, with a little room either side.
    let label = |s: &str| text_width(s, STRIP_LABEL_SIZE).ceil() as u32 + 6;
    let cell = tw.max(
        tiles
            .iter()
            .map(|t| label(&t.1).max(label(&t.2)))
            .max()
            .unwrap_or(0),
    );
    let n = tiles.len() as u32;
    let title_width = text_width(title, STRIP_TITLE_SIZE).ceil() as u32;
    let width = (n * (cell + STRIP_GAP) + STRIP_GAP).max(title_width + 2 * STRIP_GAP);
    let height = STRIP_TITLE + STRIP_LABEL + th + STRIP_GAP;
    let mut img = RgbImage::from_pixel(width, height, Rgb(STRIP_BACKGROUND));
    let title_top = STRIP_GAP as f64;
    draw_text(
        &mut img,
        title,
        STRIP_GAP as f64,
        title_top,
        STRIP_TITLE_SIZE,
        0.0,
        STRIP_INK,
    );
    for (i, (tile, line1, line2)) in tiles.iter().enumerate() {
        let x0 = STRIP_GAP + i as u32 * (cell + STRIP_GAP);
        let cx = x0 as f64 + 0.5 * cell as f64;
        let top = STRIP_TITLE as f64;
        draw_text(&mut img, line1, cx, top, STRIP_LABEL_SIZE, 0.5, STRIP_INK);
        draw_text(
            &mut img,
            line2,
            cx,
            top + 1.25 * STRIP_LABEL_SIZE,
            STRIP_LABEL_SIZE,
            0.5,
            STRIP_INK,
        );
        let tx = x0 + (cell - tile.width()) / 2;
        image::imageops::replace(
            &mut img,
            tile,
            tx as i64,
            (STRIP_TITLE + STRIP_LABEL) as i64,
        );
    }
    img
}

fn write_text(path: &Path, text: &str) -> Result<()> {
    output::write_atomically(path, |w| {
        use std::io::Write;
        w.write_all(text.as_bytes())?;
        Ok(())
    })
}

// ---------------------------------------------------------------------------------------------
// The run
// ---------------------------------------------------------------------------------------------

/// Checks the options before anything is rendered or written.
pub fn check_options(opts: &FiguresOptions) -> Result<()> {
    if opts.size < 8 {
        bail!(
            "--width {}: the figures need at least 8 × 8 pixels",
            opts.size
        );
    }
    if opts.size > 2048 {
        bail!(
            "--width {}: at most 2048 (the strips put several images side by side)",
            opts.size
        );
    }
    if opts.reference_spp < 64 {
        bail!(
            "--reference-spp {}: a reference needs at least 64 samples per pixel",
            opts.reference_spp
        );
    }
    if opts.seed.checked_add(REFERENCE_SEED_OFFSET).is_none() {
        bail!(
            "--seed {}: at most {} (the references use seed + {REFERENCE_SEED_OFFSET:#x})",
            opts.seed,
            u32::MAX - REFERENCE_SEED_OFFSET
        );
    }
    Ok(())
}

/// Renders every figure into `opts.out_dir` (created if missing); `say` receives progress lines.
pub fn run(
    ctx: &GpuContext,
    opts: &FiguresOptions,
    mut say: impl FnMut(&str),
) -> Result<FiguresResult> {
    check_options(opts)?;
    let dir = &opts.out_dir;
    if dir.exists() && !dir.is_dir() {
        bail!("{} exists and is not a directory", dir.display());
    }
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let shadow = PreparedScene::new(ctx, builtin::soft_shadow())?;
    let cornell = PreparedScene::new(ctx, builtin::cornell_box())?;
    let scene_of = |g: Group| match g {
        Group::Path => &cornell,
        _ => &shadow,
    };
    let ref_seed = opts.seed + REFERENCE_SEED_OFFSET;
    let size = opts.size;
    let mut files = Vec::new();
    let mut rows = Vec::new();
    let mut references: Vec<(Group, Reference, PixelStats, String)> = Vec::new();
    let mut md_refs = String::new();

    for fig in figures() {
        if !references.iter().any(|r| r.0 == fig.group) {
            let g = fig.group;
            let e = g.reference_estimator();
            say(&format!(
                "reference for {}: {} spp, {}, independent sampler, seed {ref_seed} (shared by \
                 every {} figure)",
                g.name(),
                opts.reference_spp,
                e.name(),
                g.name()
            ));
            let c = config("reference", e, SamplerKind::Independent, opts.reference_spp);
            let r = render(scene_of(g), g, &c, size, ref_seed)?;
            let path = dir.join(format!("reference-{}.png", g.name()));
            output::write_png(&path, size, size, &r.stats.mean, g.exposure())?;
            files.push(path);
            let desc = format!(
                "- `{}` ({}): {}, {} spp, independent sampler, seed {ref_seed}, {:.1} s wall; \
                 relative standard error {:.3}%",
                g.name(),
                scene_of(g).scene.name,
                e.name(),
                opts.reference_spp,
                r.wall,
                100.0 * r.stats.relative_std_error()
            );
            say(&desc);
            md_refs.push_str(&desc);
            md_refs.push('\n');
            references.push((g, reference_from_stats(&r.stats), r.stats, e.name()));
        }
        let (_, reference, ref_stats, _) = references
            .iter()
            .find(|r| r.0 == fig.group)
            .expect("the group's reference was rendered above");
        let mut tiles = Vec::new();
        for c in &fig.configs {
            let r = render(scene_of(fig.group), fig.group, c, size, opts.seed)?;
            let err = image_error(&r.stats, reference);
            let row = Row {
                figure: fig.name.to_string(),
                configuration: c.label.to_string(),
                estimator: c.estimator.name(),
                sampler: c.sampler.name().to_string(),
                spp: c.spp,
                wall_seconds: r.wall,
                cpu_seconds: r.cpu,
                rmse: err.mse.max(0.0).sqrt(),
                mse: err.mse,
                rel_mse: err.rel_mse,
                // Below the reference's own error the MSE is not resolved: no efficiency.
                efficiency: if err.mse > 0.0 {
                    1.0 / (err.mse * r.wall)
                } else {
                    f64::NAN
                },
                error_correlation: neighbour_error_correlation(&r.stats, reference),
            };
            say(&format!(
                "{:<18} {:<16} {:>3} spp  {:>7.3} s wall {:>7.3} s CPU  RMSE {:.5}  efficiency {:.4e}  error correlation {:+.3}",
                row.figure,
                row.configuration,
                row.spp,
                row.wall_seconds,
                row.cpu_seconds,
                row.rmse,
                row.efficiency,
                row.error_correlation
            ));
            let path = dir.join(format!("{}-{}.png", fig.name, slug(c.label)));
            output::write_png(&path, size, size, &r.stats.mean, fig.group.exposure())?;
            files.push(path);
            tiles.push((
                tone_mapped(&r.stats, fig.group.exposure()),
                c.label.to_string(),
                format!("RMSE {:.4}", row.rmse),
            ));
            rows.push(row);
        }
        tiles.push((
            tone_mapped(ref_stats, fig.group.exposure()),
            "reference".to_string(),
            format!("{} spp", opts.reference_spp),
        ));
        let path = dir.join(format!("{}.png", fig.name));
        let img = strip(fig.title, &tiles);
        output::write_rgb8_png(&path, img.width(), img.height(), img.as_raw())?;
        files.push(path);
    }

    let csv_path = dir.join("figures.csv");
    write_text(&csv_path, &csv(&rows))?;
    files.push(csv_path);
    let md_path = dir.join("figures.md");
    write_text(&md_path, &markdown(&rows, opts, &md_refs, &ctx.info.name))?;
    files.push(md_path);
    Ok(FiguresResult { rows, files })
}

// ---------------------------------------------------------------------------------------------
// The table
// ---------------------------------------------------------------------------------------------

fn cells(r: &Row) -> [String; 11] {
    [
        r.figure.clone(),
        r.configuration.clone(),
        r.estimator.clone(),
        r.sampler.clone(),
        r.spp.to_string(),
        format!("{:.4}", r.wall_seconds),
        format!("{:.4}", r.cpu_seconds),
        format!("{:.6}", r.rmse),
        format!("{:.6}", r.rel_mse),
        format!("{:.5e}", r.efficiency),
        format!("{:.4}", r.error_correlation),
    ]
}

fn csv(rows: &[Row]) -> String {
    let mut s = COLUMNS.join(",");
    s.push('\n');
    for r in rows {
        let c = cells(r);
        // Configuration labels may hold spaces and parentheses, never commas or quotes.
        s.push_str(&c.join(","));
        s.push('\n');
    }
    s
}

fn markdown(rows: &[Row], opts: &FiguresOptions, refs: &str, adapter: &str) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "Figures at {0}×{0}, configurations with seed {1}, on {adapter}.\n\nReferences (one per \
         scene and estimator group):\n\n{refs}",
        opts.size, opts.seed
    );
    let _ = writeln!(s, "| {} |", COLUMNS.join(" | "));
    let _ = writeln!(s, "|{}", "---|".repeat(COLUMNS.len()));
    for r in rows {
        let _ = writeln!(s, "| {} |", cells(r).join(" | "));
    }
    let _ = writeln!(
        s,
        "\nRMSE and rel_mse: per-pixel luminance against the group's reference (MSE less the \
         reference's own variance); seconds: the render alone, wall clock and process CPU \
         (lavapipe's threads included); efficiency = 1 / (MSE · wall_seconds); \
         error_correlation: Pearson r of neighbouring pixels' errors."
    );
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slugs_are_file_name_safe() {
        assert_eq!(slug("centre (biased)"), "centre-biased");
        assert_eq!(slug("36 spp"), "36-spp");
        assert_eq!(slug("light-area"), "light-area");
    }

    #[test]
    fn every_configuration_is_a_valid_estimator_and_names_are_unique() {
        let figs = figures();
        let mut names = std::collections::HashSet::new();
        for f in &figs {
            assert!(names.insert(f.name));
            let mut labels = std::collections::HashSet::new();
            for c in &f.configs {
                assert!(labels.insert(slug(c.label)), "{} {}", f.name, c.label);
                Estimator::new(c.estimator.integrator, c.estimator.strategy).unwrap();
            }
        }
        assert_eq!(figs.iter().map(|f| f.configs.len()).sum::<usize>(), 14);
    }

    #[test]
    fn bad_options_are_refused_before_any_work() {
        let ok = FiguresOptions::quick(PathBuf::from("unused"));
        assert!(check_options(&ok).is_ok());
        for bad in [
            FiguresOptions {
                size: 0,
                ..ok.clone()
            },
            FiguresOptions {
                reference_spp: 1,
                ..ok.clone()
            },
            FiguresOptions {
                seed: u32::MAX,
                ..ok.clone()
            },
        ] {
            assert!(check_options(&bad).is_err());
        }
    }
}
