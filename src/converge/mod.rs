//! Error against run time: every render measures its own error, and `pathlab converge` measures
//! the true error against a reference to check the prediction (the stopping rule of
//! `pathlab render --target-error` is in `crate::render::target`).
//!
//! # The convergence study (`pathlab converge`)
//! Each configuration (a sampler with an estimator: `path`, or a direct-lighting or irradiance
//! strategy such as `direct/light-area`) renders `R` replicas, replica `r` with seed `r + 1`, in waves of 1, 2, 4, … samples per pixel until its share of the budget
//! (budget / configurations: the wall seconds of its own waves, analysis included) would be
//! exceeded by the next wave. Waves of equal spp run together, the configurations' replicas in
//! turn (replica 1 of every configuration at that spp, then replica 2, …), and the waves in order
//! of spp, so that a shared machine's slow and fast spells fall on the rows a by-time ratio
//! compares alike.
//! Samplers that place a planned number of samples (stratified, lhs) start a fresh render for
//! every wave; the others continue one progressive render per replica, so a wave's seconds are
//! the time to reach its spp from zero either way. In a study with adaptive modes every wave is a
//! fresh render, so that the seconds a by-time ratio compares were all timed at that wave. The
//! reference is a file (`--reference`) or a long independent-sampler render with seed 0x5EED
//! (`--reference-spp`), written to `OUTDIR/reference.exr`. Strategies of one integrator estimate the same image, so they share
//! a reference; each other integrator gets its own (`reference-direct.exr`,
//! `reference-irradiance.exr`), rendered with its `mis-power` strategy, and a `--reference`
//! file is accepted only for estimators of one integrator.
//!
//! All errors are of the per-pixel luminance (Rec. 709, [`crate::stats::luminance`]) over the
//! P pixels, x_rp being replica r's mean in pixel p and ref_p the reference's.
//!
//! ## Columns of `converge.csv` (one row per configuration and wave; `converge.json` has the
//! same rows under `waves`, plus the run's settings and the fitted slopes under `fits`)
//! | column | meaning |
//! |---|---|
//! | `sampler` | the sampler of the configuration |
//! | `estimator` | the estimator (`path`, `direct/light-area`, …) |
//! | `replicas` | R |
//! | `spp` | samples per pixel of each replica at this wave |
//! | `wall_seconds` | wall-clock render seconds to reach `spp`, mean over replicas (kernel compile excluded) |
//! | `cpu_seconds` | process CPU seconds (all threads, lavapipe's included) of the same, mean over replicas; not GPU time |
//! | `gpu_seconds` | device seconds of the same from timestamp queries (see `render/timer.rs`), mean over replicas; empty (`NaN`; `null` in JSON) where the adapter has no timestamps |
//! | `mse_raw` | mean_r mean_p (x_rp − ref_p)² |
//! | `ref_var` | the reference's own variance of the mean, mean over pixels (0 if the file has no `stderr` layers) |
//! | `mse` | `mse_raw − ref_var`: the MSE against the converged image |
//! | `rmse` | sqrt(max(mse, 0)) |
//! | `rel_rmse` | `rmse` / mean_p ref_p |
//! | `rel_mse` | mean_r mean_p (x_rp − ref_p)² / (ref_p² + ε), ε = [`REL_MSE_EPSILON`] (not corrected for `ref_var`) |
//! | `variance` | replica spread: mean_p of the unbiased variance over replicas of x_rp (NaN for R = 1) |
//! | `bias2` | mean_p (mean_r x_rp − ref_p)² − variance/R − ref_var: unbiased estimate of the squared bias (may be slightly negative by noise; NaN for R = 1) |
//! | `predicted_rmse` | the error predicted from the render's own samples (see `prediction_method`) |
//! | `predicted_rel_rmse` | `predicted_rmse` / mean_p ref_p |
//! | `prediction_method` | `sample-variance`: sqrt(mean_r mean_p s²_rp / n) from each replica's per-sample variance (independent samplers); `replica-spread`: sqrt(`variance`) (dependent samplers, R ≥ 2); `none` |
//! | `efficiency` | 1 / (`mse` · `wall_seconds`) |
//! | `rel_efficiency` | 1 / (`rel_mse` · `wall_seconds`): the equal-error figure of `ab.py` and of adaptive sampling, which spends samples by relative error |
//! | `resolved` | `mse ≥ ref_var`: the error is at least the reference's own, so it is measured; below that the reference's noise dominates `mse_raw` and the row's true errors are not trustworthy (fits and the 1% time use resolved rows only) |
//!
//! mse = variance + bias² holds exactly by construction (mean_r of the squared error splits into
//! the spread about the replica mean and the replica mean's error).
//!
//! ## Adaptive sampling
//! `--adaptive none,pilot,threshold` runs each sampler (independent only, for the adaptive
//! modes) also as an adaptive render ([`crate::render::adaptive`]); its rows name the sampler
//! `independent+adaptive-pilot` and so on. An adaptive wave is a fresh render at a mean budget
//! of `spp` samples per pixel (pilot included), waves from 16 spp, so its seconds are those of
//! the whole budget; `bias2` then shows the threshold mode's bias. The study also prints (and
//! `converge.json` keeps as `allocation_bound`) the most any allocation could gain at equal spp,
//! [`allocation_bound`] of the reference's per-sample variances: a gain the adaptive rows cannot
//! be expected to reach, since they must estimate the variances first.
//! For every spp that an adaptive configuration and uniform sampling (same sampler and
//! estimator) both reached, it prints the adaptive one's [`Gain`]: uniform `rel_mse` over its
//! own at equal spp, the same per wall second and per CPU second, and its `bias2` as a share of
//! its `mse`; `converge.json` keeps them under `gains`.
//!
//! ## Slopes
//! [`fit_slope`] is the least-squares slope of ln `rmse` on ln `spp` (and on ln `wall_seconds`)
//! over the resolved rows; −1/2 for plain Monte Carlo. The plots show `rel_rmse` (so that
//! estimators of different quantities share axes) for every row with a positive `rmse`.

pub mod cli;

use crate::integrator::{Estimator, Integrator, Strategy};
use crate::output::{self, ImageMeta};
use crate::plot;
use crate::render::adaptive::{self, AdaptiveGoal, AdaptiveMode};
use crate::render::{PreparedScene, RenderReport, RenderSettings, Renderer};
use crate::sampler::SamplerKind;
use crate::scene::{Camera, Scene};
use crate::stats::{luminance, PixelStats, LUMINANCE_WEIGHTS};
use crate::timing::Stopwatch;
use anyhow::{bail, Context, Result};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// ε in the relative MSE's denominator ref² + ε, so that black pixels do not dominate.
pub const REL_MSE_EPSILON: f64 = 1e-4;

/// Seed of a reference rendered by `converge` (replicas use seeds 1..=R).
pub const REFERENCE_SEED: u32 = 0x5EED;

/// The CSV columns, in order.
pub const COLUMNS: [&str; 21] = [
    "sampler",
    "estimator",
    "replicas",
    "spp",
    "wall_seconds",
    "cpu_seconds",
    "gpu_seconds",
    "mse_raw",
    "ref_var",
    "mse",
    "rmse",
    "rel_rmse",
    "rel_mse",
    "variance",
    "bias2",
    "predicted_rmse",
    "predicted_rel_rmse",
    "prediction_method",
    "efficiency",
    "resolved",
    "rel_efficiency",
];

// The convergence study

/// Where the reference image comes from.
#[derive(Clone, Debug)]
pub enum ReferenceSource {
    File(PathBuf),
    Render { spp: u64 },
}

/// Settings of a convergence study.
#[derive(Clone, Debug)]
pub struct ConvergeOptions {
    pub width: u32,
    pub height: u32,
    pub max_depth: u32,
    pub samplers: Vec<SamplerKind>,
    /// Every sampler is run with each of these.
    pub estimators: Vec<Estimator>,
    /// Wall-clock seconds for all configurations together (the reference not included).
    pub budget: f64,
    pub replicas: u32,
    pub reference: ReferenceSource,
    pub out_dir: PathBuf,
    /// Every sampler also runs with each of these (`None`: uniform sampling).
    pub adaptive: Vec<Option<AdaptiveMode>>,
}

/// One row of `converge.csv` (see the module documentation for the columns).
#[derive(Clone, Debug, Serialize)]
pub struct Wave {
    pub sampler: String,
    pub estimator: String,
    pub replicas: u32,
    pub spp: u64,
    pub wall_seconds: f64,
    pub cpu_seconds: f64,
    pub gpu_seconds: f64,
    pub mse_raw: f64,
    pub ref_var: f64,
    pub mse: f64,
    pub rmse: f64,
    pub rel_rmse: f64,
    pub rel_mse: f64,
    pub variance: f64,
    pub bias2: f64,
    pub predicted_rmse: f64,
    pub predicted_rel_rmse: f64,
    pub prediction_method: String,
    pub efficiency: f64,
    pub resolved: bool,
    pub rel_efficiency: f64,
}

impl Wave {
    fn csv_fields(&self) -> Vec<String> {
        vec![
            self.sampler.clone(),
            self.estimator.clone(),
            self.replicas.to_string(),
            self.spp.to_string(),
            self.wall_seconds.to_string(),
            self.cpu_seconds.to_string(),
            if self.gpu_seconds.is_finite() {
                self.gpu_seconds.to_string()
            } else {
                String::new()
            },
            self.mse_raw.to_string(),
            self.ref_var.to_string(),
            self.mse.to_string(),
            self.rmse.to_string(),
            self.rel_rmse.to_string(),
            self.rel_mse.to_string(),
            self.variance.to_string(),
            self.bias2.to_string(),
            self.predicted_rmse.to_string(),
            self.predicted_rel_rmse.to_string(),
            self.prediction_method.clone(),
            self.efficiency.to_string(),
            self.resolved.to_string(),
            self.rel_efficiency.to_string(),
        ]
    }
}

/// The fitted slopes of one configuration and the seconds it needs for 1% relative RMSE.
#[derive(Clone, Debug, Serialize)]
pub struct Fit {
    pub sampler: String,
    pub estimator: String,
    /// d ln rmse / d ln spp.
    pub slope_spp: Option<f64>,
    /// d ln rmse / d ln wall_seconds.
    pub slope_seconds: Option<f64>,
    /// Wall seconds to reach 1% relative RMSE.
    pub seconds_to_1pct: Option<f64>,
    /// Process CPU seconds to reach 1% relative RMSE, the same way: steadier than wall seconds
    /// on a shared machine, and on lavapipe the device's work is the process's CPU time.
    pub cpu_seconds_to_1pct: Option<f64>,
    /// Whether `seconds_to_1pct` is extrapolated from the fitted slope (not reached).
    pub extrapolated: bool,
}

/// A finished study.
#[derive(Clone, Debug)]
pub struct ConvergeResult {
    pub waves: Vec<Wave>,
    pub fits: Vec<Fit>,
    pub reference_description: String,
    /// Per integrator, the reference's [`allocation_bound`].
    pub allocation_bounds: std::collections::BTreeMap<String, Option<f64>>,
    /// Each adaptive configuration against uniform sampling with its sampler and estimator.
    pub gains: Vec<Gain>,
}

/// An adaptive configuration's gain over uniform sampling at one spp both reached: how many
/// times lower its relative MSE is, at equal spp and per second (`rel_efficiency` by wall
/// seconds, and the same by process CPU seconds).
#[derive(Clone, Debug, Serialize)]
pub struct Gain {
    pub sampler: String,
    pub against: String,
    pub spp: u64,
    /// uniform `rel_mse` / adaptive `rel_mse`.
    pub equal_spp: f64,
    /// (`rel_mse` · `wall_seconds`) of uniform over the adaptive one's.
    pub by_wall: f64,
    /// (`rel_mse` · `cpu_seconds`) of uniform over the adaptive one's.
    pub by_cpu: f64,
    /// The adaptive configuration's `bias2` / `mse` (its bias's share of its error; noise
    /// around 0 for an unbiased mode).
    pub bias2_share: f64,
}

/// The gains of the `adaptive` waves over the `uniform` ones at the spp both have.
pub fn gains_against_uniform(adaptive: &[Wave], uniform: &[Wave]) -> Vec<Gain> {
    adaptive
        .iter()
        .filter_map(|a| {
            let u = uniform.iter().find(|u| u.spp == a.spp)?;
            Some(Gain {
                sampler: a.sampler.clone(),
                against: u.sampler.clone(),
                spp: a.spp,
                equal_spp: u.rel_mse / a.rel_mse,
                by_wall: (u.rel_mse * u.wall_seconds) / (a.rel_mse * a.wall_seconds),
                by_cpu: (u.rel_mse * u.cpu_seconds) / (a.rel_mse * a.cpu_seconds),
                bias2_share: a.bias2 / a.mse,
            })
        })
        .collect()
}

/// Least-squares slope of ln y on ln x over the points with both positive and finite; `None`
/// with fewer than two distinct x.
pub fn fit_slope(points: &[(f64, f64)]) -> Option<f64> {
    Some(fit_line(points)?.1)
}

/// Intercept and slope of ln y = a + b ln x.
fn fit_line(points: &[(f64, f64)]) -> Option<(f64, f64)> {
    let logs: Vec<(f64, f64)> = points
        .iter()
        .filter(|(x, y)| *x > 0.0 && *y > 0.0 && x.is_finite() && y.is_finite())
        .map(|(x, y)| (x.ln(), y.ln()))
        .collect();
    if logs.len() < 2 {
        return None;
    }
    let n = logs.len() as f64;
    let mx = logs.iter().map(|p| p.0).sum::<f64>() / n;
    let my = logs.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = logs.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = logs.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    if sxx <= 0.0 {
        return None;
    }
    let b = sxy / sxx;
    Some((my - b * mx, b))
}

/// Seconds to reach relative RMSE `target`: those of the first wave at or below it, else
/// extrapolated (`true` in the second field): the spp needed from the least-squares line of
/// ln rel_rmse on ln spp over the waves of at least 4 spp (all waves if fewer than two), and the
/// seconds from the last wave's, scaled in proportion to spp. (A fit on ln seconds would be
/// skewed by the fixed per-wave costs that dominate the first waves' seconds.)
///
/// `seconds` picks the clock (`|w| w.wall_seconds`, `|w| w.cpu_seconds`).
pub fn seconds_to_reach(
    waves: &[&Wave],
    target: f64,
    seconds: fn(&Wave) -> f64,
) -> (Option<f64>, bool) {
    if let Some(w) = waves.iter().find(|w| w.rel_rmse <= target) {
        return (Some(seconds(w)), false);
    }
    let Some(last) = waves.last() else {
        return (None, true);
    };
    let late: Vec<&&Wave> = waves.iter().filter(|w| w.spp >= 4).collect();
    let chosen: Vec<&&Wave> = if late.len() >= 2 {
        late
    } else {
        waves.iter().collect()
    };
    let pts: Vec<(f64, f64)> = chosen.iter().map(|w| (w.spp as f64, w.rel_rmse)).collect();
    match fit_line(&pts) {
        Some((a, b)) if b < 0.0 => {
            let spp = ((target.ln() - a) / b).exp();
            (Some(seconds(last) * spp / last.spp as f64), true)
        }
        _ => (None, true),
    }
}

/// The reference's per-pixel luminance and its mean variance of the mean.
pub(crate) struct Reference {
    pub(crate) luminance: Vec<f64>,
    pub(crate) var_of_mean: f64,
    /// [`allocation_bound`] of the reference's per-sample luminance variances (`None` for a
    /// file without a `variance.Y` layer).
    pub(crate) allocation_bound: Option<f64>,
}

/// The most any per-pixel allocation of a fixed number of samples can lower the relative MSE
/// (as `rel_mse` weighs pixels) below uniform sampling's: with a_i = σ_i² / (ref_i² + ε), σ_i²
/// pixel i's variance of one sample, n_i samples give Σ a_i / n_i, which for Σ n_i = N is least
/// at n_i ∝ √a_i (Lagrange), so the gain is mean(a) / mean(√a)². It bounds adaptive sampling at
/// equal spp when every pixel's samples cost the same, and it is an estimate: a's own noise
/// (from the reference's finite samples) raises it a little. `None` when no pixel has variance.
pub fn allocation_bound(a: &[f64]) -> Option<f64> {
    let n = a.len() as f64;
    let mean = a.iter().sum::<f64>() / n;
    let root = a.iter().map(|v| v.max(0.0).sqrt()).sum::<f64>() / n;
    (root > 0.0 && mean.is_finite()).then(|| mean / (root * root))
}

/// [`allocation_bound`] of per-sample luminance variances against the reference `luminance`.
fn bound_of(variance: impl Iterator<Item = f64>, luminance: &[f64]) -> Option<f64> {
    let a: Vec<f64> = variance
        .zip(luminance)
        .map(|(v, &r)| v / (r * r + REL_MSE_EPSILON))
        .collect();
    allocation_bound(&a)
}

/// One image's luminance error against a reference (the columns of the same names).
pub(crate) struct ImageError {
    pub(crate) mse: f64,
    pub(crate) rel_mse: f64,
}

/// `mse` = mean_p (x_p − ref_p)² − ref_var and `rel_mse` as in the table above, for one image.
pub(crate) fn image_error(image: &PixelStats, reference: &Reference) -> ImageError {
    let (mut mse_raw, mut rel_mse) = (0.0, 0.0);
    for (&x, &r) in image.luminance_mean.iter().zip(&reference.luminance) {
        let e2 = (x as f64 - r).powi(2);
        mse_raw += e2;
        rel_mse += e2 / (r * r + REL_MSE_EPSILON);
    }
    let p = reference.luminance.len().max(1) as f64;
    ImageError {
        mse: mse_raw / p - reference.var_of_mean,
        rel_mse: rel_mse / p,
    }
}

pub(crate) fn reference_from_stats(stats: &PixelStats) -> Reference {
    let p = stats.luminance_variance.len().max(1) as f64;
    let luminance: Vec<f64> = stats.luminance_mean.iter().map(|&l| l as f64).collect();
    Reference {
        allocation_bound: bound_of(
            stats.luminance_variance.iter().map(|&v| v as f64),
            &luminance,
        ),
        luminance,
        var_of_mean: (0..stats.luminance_variance.len())
            .map(|i| stats.luminance_variance_of_mean(i))
            .sum::<f64>()
            / p,
    }
}

/// Reads a reference EXR; its luminance standard error is taken as Σ w_c stderr_c (the channels
/// of a render are close to fully correlated), 0 without `stderr` layers.
fn reference_from_file(
    path: &Path,
    width: u32,
    height: u32,
    integrator: Integrator,
    say: &mut impl FnMut(&str),
) -> Result<(Reference, String)> {
    let img = output::read_exr(path)
        .with_context(|| format!("cannot read the reference {}", path.display()))?;
    // pathlab writes the estimator as `integrator/strategy`: a reference of another quantity
    // would measure every wave against the wrong image.
    match img.attributes.get("integrator") {
        Some(e) if e.split('/').next() != Some(integrator.name()) => bail!(
            "reference {} was rendered with the {e} estimator, but the study's estimators are of \
             the {} integrator: give a reference of that integrator (or none, and one is rendered)",
            path.display(),
            integrator.name()
        ),
        Some(_) => {}
        None => say(&format!(
            "warning: reference {} does not say which integrator rendered it; assuming {}",
            path.display(),
            integrator.name()
        )),
    }
    if img.width != width || img.height != height {
        bail!(
            "reference {} is {}×{}, but the study renders {}×{} (give --width {} --height {})",
            path.display(),
            img.width,
            img.height,
            width,
            height,
            img.width,
            img.height
        );
    }
    let luminance: Vec<f64> = img.mean.iter().map(|&m| luminance(m) as f64).collect();
    let allocation_bound = img
        .luminance_variance
        .as_ref()
        .and_then(|v| bound_of(v.iter().map(|&v| v as f64), &luminance));
    let var_of_mean = match &img.std_error {
        Some(se) => {
            se.iter()
                .map(|s| {
                    let l: f64 = (0..3)
                        .map(|c| LUMINANCE_WEIGHTS[c] as f64 * s[c] as f64)
                        .sum();
                    l * l
                })
                .sum::<f64>()
                / se.len().max(1) as f64
        }
        None => 0.0,
    };
    Ok((
        Reference {
            luminance,
            var_of_mean,
            allocation_bound,
        },
        format!("reference: {}", path.display()),
    ))
}

fn settings(opts: &ConvergeOptions, sampler: SamplerKind, seed: u32) -> RenderSettings {
    RenderSettings {
        width: opts.width,
        height: opts.height,
        max_depth: opts.max_depth,
        seed,
        sampler,
        ..Default::default()
    }
}

/// The estimator that renders an integrator's reference: its default strategy (mis-power, which
/// every integrator takes).
fn reference_estimator(integrator: Integrator) -> Estimator {
    Estimator {
        integrator,
        strategy: Strategy::default(),
    }
}

/// Where a rendered reference for `integrator` is written in `dir`.
pub fn reference_path(dir: &Path, integrator: Integrator) -> PathBuf {
    match integrator {
        Integrator::Path => dir.join("reference.exr"),
        i => dir.join(format!("reference-{}.exr", i.name())),
    }
}

/// Renders (or reads) the reference of one integrator.
fn make_reference(
    prepared: &PreparedScene,
    camera: &Camera,
    opts: &ConvergeOptions,
    integrator: Integrator,
    say: &mut impl FnMut(&str),
) -> Result<(Reference, String)> {
    let spp = match &opts.reference {
        ReferenceSource::File(path) => {
            return reference_from_file(path, opts.width, opts.height, integrator, say)
        }
        ReferenceSource::Render { spp } => *spp,
    };
    if spp < 2 {
        bail!("--reference-spp must be at least 2");
    }
    let estimator = reference_estimator(integrator);
    let path = reference_path(&opts.out_dir, integrator);
    say(&format!(
        "no --reference given: rendering one for {} with {spp} spp ({}, independent sampler, \
         seed {REFERENCE_SEED:#x}) to {}",
        integrator.name(),
        estimator.label(),
        path.display()
    ));
    let s = settings(opts, SamplerKind::Independent, REFERENCE_SEED);
    let mut r = Renderer::with_estimator(prepared, camera, &s, estimator)?;
    let report = r.render_spp(spp)?;
    let stats = r.sums()?.stats();
    let meta = ImageMeta {
        spp: report.spp,
        seconds: report.seconds,
        seed: REFERENCE_SEED as u64,
        adapter: prepared.ctx.info.name.clone(),
        scene: prepared.scene.name.clone(),
        extra: vec![
            ("max_depth".into(), opts.max_depth.to_string()),
            ("integrator".into(), estimator.name()),
            ("sampler".into(), "independent".into()),
        ],
    };
    output::write_exr(&path, &stats, &meta)?;
    say(&format!(
        "reference: {spp} spp in {:.1} s, {}",
        report.seconds,
        stats.error_summary().describe()
    ));
    Ok((
        reference_from_stats(&stats),
        format!(
            "{}: rendered, {spp} spp, {}, independent sampler, seed {REFERENCE_SEED:#x}",
            integrator.name(),
            estimator.label()
        ),
    ))
}

/// Runs the study and writes `converge.csv`, `converge.json` and the plots into `out_dir`;
/// `say` receives the lines meant for stdout.
pub fn run(
    prepared: &PreparedScene,
    camera: &Camera,
    opts: &ConvergeOptions,
    mut say: impl FnMut(&str),
) -> Result<ConvergeResult> {
    let scene = &prepared.scene;
    if opts.samplers.is_empty() {
        bail!("--sampler: give at least one sampler");
    }
    if opts.estimators.is_empty() {
        bail!("--estimator: give at least one estimator");
    }
    if opts.replicas == 0 {
        bail!("--replicas must be at least 1");
    }
    if let Some(s) = opts.samplers.iter().find(|s| s.deterministic()) {
        bail!(
            "--sampler {}: it ignores the seed, so its replicas would be identical and its error \
             cannot be measured by replica spread (see `pathlab figures` for its comparison)",
            s.name()
        );
    }
    if !(opts.budget > 0.0 && opts.budget.is_finite()) {
        bail!(
            "--budget must be a positive number of seconds, not {}",
            opts.budget
        );
    }
    if let Some(e) = opts.estimators.iter().find(|e| e.strategy.biased()) {
        bail!(
            "--estimator {}: the strategy is biased (its error levels off at the bias), so its \
             convergence is not a rate to measure; compare it with `pathlab figures` instead",
            e.label()
        );
    }
    let mut integrators: Vec<Integrator> = Vec::new();
    for e in &opts.estimators {
        if !integrators.contains(&e.integrator) {
            integrators.push(e.integrator);
        }
    }
    if let (ReferenceSource::File(path), true) = (&opts.reference, integrators.len() > 1) {
        bail!(
            "--reference {}: one reference image serves the estimators of one integrator, but \
             --estimator mixes {} (run them separately, or leave --reference out)",
            path.display(),
            integrators
                .iter()
                .map(|i| i.name())
                .collect::<Vec<_>>()
                .join(" and ")
        );
    }
    std::fs::create_dir_all(&opts.out_dir)
        .with_context(|| format!("cannot create {}", opts.out_dir.display()))?;

    // The references, one per integrator
    let mut references: Vec<(Integrator, Reference, f64)> = Vec::new();
    let mut descriptions = Vec::new();
    let mut bounds = std::collections::BTreeMap::new();
    for &integrator in &integrators {
        let (reference, description) =
            make_reference(prepared, camera, opts, integrator, &mut say)?;
        let mean = reference.luminance.iter().sum::<f64>() / reference.luminance.len() as f64;
        if mean.is_nan() || mean <= 0.0 {
            bail!(
                "the {} reference of {} is black (mean luminance {mean}): relative errors are \
                 undefined",
                integrator.name(),
                scene.name
            );
        }
        match reference.allocation_bound {
            Some(b) => say(&format!(
                "allocation bound ({}): no per-pixel allocation lowers the relative MSE at equal \
                 spp more than {b:.2}× below uniform sampling's (mean(a) / mean(√a)² of the \
                 reference's a = σ² / (ref² + ε))",
                integrator.name()
            )),
            None => say(&format!(
                "allocation bound ({}): unknown (the reference has no per-sample variance)",
                integrator.name()
            )),
        }
        bounds.insert(integrator.name().to_string(), reference.allocation_bound);
        references.push((integrator, reference, mean));
        descriptions.push(description);
    }

    // The configurations, each in waves of doubling spp
    let modes: &[Option<AdaptiveMode>] = if opts.adaptive.is_empty() {
        &[None]
    } else {
        &opts.adaptive
    };
    let configs: Vec<(Estimator, SamplerKind, Option<AdaptiveMode>)> = opts
        .estimators
        .iter()
        .flat_map(|&e| {
            opts.samplers
                .iter()
                .flat_map(move |&s| modes.iter().map(move |&a| (e, s, a)))
        })
        .collect();
    for &(estimator, sampler, mode) in &configs {
        if let Some(mode) = mode {
            if estimator != Estimator::default() {
                bail!(
                    "--adaptive {}: adaptive sampling renders with the path integrator only, not \
                     {}",
                    mode.name(),
                    estimator.label()
                );
            }
            adaptive::check(
                sampler,
                &AdaptiveGoal {
                    spp: Some(16),
                    ..Default::default()
                },
            )?;
        }
    }
    let share = opts.budget / configs.len() as f64;
    let adaptive_study = configs.iter().any(|c| c.2.is_some());
    let seeds: Vec<u32> = (1..=opts.replicas).collect();
    let mut runs: Vec<Run> = Vec::new();
    for &(estimator, sampler, mode) in &configs {
        let (_, reference, ref_mean) = references
            .iter()
            .find(|(i, _, _)| *i == estimator.integrator)
            .context("internal: no reference for an estimator's integrator")?;
        let mut run = Run {
            estimator,
            sampler,
            mode,
            label: match mode {
                Some(m) => format!("{}+adaptive-{}", sampler.name(), m.name()),
                None => sampler.name().to_string(),
            },
            reference,
            ref_mean: *ref_mean,
            // With adaptive modes in the study, uniform sampling renders afresh at each wave too:
            // a progressive render's seconds would add up its earlier waves', timed apart from
            // the adaptive render they are compared with.
            fresh: sampler.needs_total() || adaptive_study,
            renderers: Vec::new(),
            wall: vec![0.0; seeds.len()],
            cpu: vec![0.0; seeds.len()],
            gpu: vec![0.0; seeds.len()],
            spp: if mode.is_some() { 16 } else { 1 },
            spent: 0.0,
            last_wave_cost: 0.0,
            waves: Vec::new(),
            done: false,
        };
        // Warm-up: lavapipe finishes a kernel's compile at its first real dispatch; keep that
        // out of the measured seconds and the budget.
        match mode {
            Some(m) => {
                render_adaptive(&mut run.new_renderer(prepared, camera, opts, 0)?, m, 16)?;
            }
            None => {
                run.new_renderer(prepared, camera, opts, 0)?.render_spp(1)?;
            }
        }
        if !run.fresh {
            for &seed in &seeds {
                let r = run.new_renderer(prepared, camera, opts, seed)?;
                run.renderers.push(r);
            }
        }
        runs.push(run);
    }
    // The configurations whose next wave has the fewest spp take it together, their replicas in
    // turn, so that waves of equal spp (the rows that by-time ratios compare) run side by side
    // and a slow or a fast spell of a shared machine falls on all of them alike (README "The
    // lamp in a dim room" measures what running them apart did).
    while let Some(next) = runs.iter().filter(|r| !r.done).map(|r| r.spp).min() {
        let active: Vec<usize> = (0..runs.len())
            .filter(|&c| !runs[c].done && runs[c].spp == next)
            .collect();
        let mut images: Vec<Vec<PixelStats>> = vec![Vec::new(); runs.len()];
        let mut costs = vec![0.0; runs.len()];
        for (i, &seed) in seeds.iter().enumerate() {
            for &c in &active {
                let started = Instant::now();
                let run = &mut runs[c];
                let mut own;
                let r = if run.fresh {
                    own = run.new_renderer(prepared, camera, opts, seed)?;
                    run.wall[i] = 0.0;
                    run.cpu[i] = 0.0;
                    run.gpu[i] = 0.0;
                    &mut own
                } else {
                    &mut run.renderers[i]
                };
                // The render's own seconds: a fresh renderer's set-up is not counted, as a
                // progressive one's is not.
                let watch = Stopwatch::start();
                let report = match run.mode {
                    Some(m) => render_adaptive(r, m, run.spp)?,
                    None => r.render_spp(run.spp)?,
                };
                let cpu = watch.cpu().unwrap_or(f64::NAN);
                images[c].push(r.sums()?.stats());
                run.cpu[i] += cpu;
                run.wall[i] += report.seconds;
                run.gpu[i] += report.gpu_seconds.unwrap_or(f64::NAN);
                costs[c] += started.elapsed().as_secs_f64();
            }
        }
        for &c in &active {
            let analysis = Instant::now();
            let run = &mut runs[c];
            let wave = Wave {
                sampler: run.label.clone(),
                ..measure(
                    run.sampler,
                    run.estimator,
                    run.spp,
                    &images[c],
                    run.reference,
                    run.ref_mean,
                    [mean(&run.wall), mean(&run.cpu), mean(&run.gpu)],
                )
            };
            // The per-pixel relative error one replica estimates from its own samples (only
            // independent samples' per-sample variance estimates the error of the mean).
            let per_pixel = match images[c].first() {
                Some(first) if run.sampler.independent_samples() && first.has_error_estimate() => {
                    let e = first.error_summary();
                    format!(
                        "per-pixel median {:.3}%, p95 {:.3}%",
                        100.0 * e.median,
                        100.0 * e.p95
                    )
                }
                _ => "per-pixel –".to_string(),
            };
            say(&format!(
                "{:<12} {:<24} {:>6} spp  {:>8.3} s  rel RMSE {:>8.4}%  predicted {:>8.4}% ({})  \
                 {per_pixel}",
                run.label,
                run.estimator.label(),
                run.spp,
                wave.wall_seconds,
                100.0 * wave.rel_rmse,
                100.0 * wave.predicted_rel_rmse,
                wave.prediction_method
            ));
            run.waves.push(wave);
            let cost = costs[c] + analysis.elapsed().as_secs_f64();
            run.spent += cost;
            // The next wave costs about twice this one (its increment doubles) for either kind.
            let next_cost = 2.0 * cost.max(run.last_wave_cost);
            run.last_wave_cost = cost;
            if (run.spp >= 4 && run.spent + next_cost > share) || run.spp >= 1 << 30 {
                run.done = true;
            } else {
                run.spp *= 2;
            }
        }
    }
    let mut gains = Vec::new();
    for a in runs.iter().filter(|r| r.mode.is_some()) {
        let uniform = runs
            .iter()
            .find(|u| u.mode.is_none() && u.sampler == a.sampler && u.estimator == a.estimator);
        if let Some(u) = uniform {
            gains.extend(gains_against_uniform(&a.waves, &u.waves));
        }
    }
    for g in &gains {
        say(&format!(
            "{:<32} against {:<12} {:>6} spp: gain {:.2}\u{d7} at equal spp, {:.2}\u{d7} by wall \
             seconds, {:.2}\u{d7} by CPU seconds; bias\u{b2} {:.0}% of its MSE",
            g.sampler,
            g.against,
            g.spp,
            g.equal_spp,
            g.by_wall,
            g.by_cpu,
            100.0 * g.bias2_share
        ));
    }
    let mut waves = Vec::new();
    let mut fits = Vec::new();
    for run in runs {
        let resolved: Vec<&Wave> = run.waves.iter().filter(|w| w.resolved).collect();
        let (seconds_to_1pct, extrapolated) = seconds_to_reach(&resolved, 0.01, |w| w.wall_seconds);
        let (cpu_seconds_to_1pct, _) = seconds_to_reach(&resolved, 0.01, |w| w.cpu_seconds);
        fits.push(Fit {
            sampler: run.label.clone(),
            estimator: run.estimator.label(),
            slope_spp: fit_slope(
                &resolved
                    .iter()
                    .map(|w| (w.spp as f64, w.rmse))
                    .collect::<Vec<_>>(),
            ),
            slope_seconds: fit_slope(
                &resolved
                    .iter()
                    .map(|w| (w.wall_seconds, w.rmse))
                    .collect::<Vec<_>>(),
            ),
            seconds_to_1pct,
            cpu_seconds_to_1pct,
            extrapolated,
        });
        waves.extend(run.waves);
    }
    let result = ConvergeResult {
        waves,
        fits,
        reference_description: descriptions.join("; "),
        allocation_bounds: bounds,
        gains,
    };
    write_results(&result, opts, scene)?;
    Ok(result)
}

/// One configuration of a study while it runs: its renders and the waves measured so far.
struct Run<'r> {
    estimator: Estimator,
    sampler: SamplerKind,
    mode: Option<AdaptiveMode>,
    label: String,
    reference: &'r Reference,
    ref_mean: f64,
    /// Whether every wave is a fresh render (planned samplers, and every configuration of a
    /// study with adaptive modes) rather than the continuation of one progressive render per
    /// replica.
    fresh: bool,
    /// The progressive renders, one per replica (empty when `fresh`).
    renderers: Vec<Renderer<'r>>,
    /// Per replica, seconds to reach the current wave's spp from zero.
    wall: Vec<f64>,
    cpu: Vec<f64>,
    gpu: Vec<f64>,
    /// Samples per pixel of the next wave.
    spp: u64,
    /// Seconds its waves took so far, analysis included (what its share of the budget counts).
    spent: f64,
    last_wave_cost: f64,
    waves: Vec<Wave>,
    done: bool,
}

impl<'r> Run<'r> {
    fn new_renderer(
        &self,
        prepared: &'r PreparedScene,
        camera: &'r Camera,
        opts: &ConvergeOptions,
        seed: u32,
    ) -> Result<Renderer<'r>> {
        let settings = settings(opts, self.sampler, seed);
        match self.mode {
            Some(_) => Renderer::adaptive(prepared, camera, &settings),
            None => Renderer::with_estimator(prepared, camera, &settings, self.estimator),
        }
    }
}

/// One adaptive render of `spp` mean samples per pixel into a new renderer `r`.
fn render_adaptive(r: &mut Renderer, mode: AdaptiveMode, spp: u64) -> Result<RenderReport> {
    let goal = AdaptiveGoal {
        spp: Some(spp),
        ..Default::default()
    };
    Ok(adaptive::render_adaptive(r, mode, goal, |_| {})?.report)
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

/// The row of one wave from the replicas' images.
fn measure(
    sampler: SamplerKind,
    estimator: Estimator,
    spp: u64,
    images: &[PixelStats],
    reference: &Reference,
    ref_mean: f64,
    [wall_seconds, cpu_seconds, gpu_seconds]: [f64; 3],
) -> Wave {
    let r = images.len() as f64;
    let p = reference.luminance.len() as f64;
    let (mut mse_raw, mut rel_mse, mut variance, mut mean_err2, mut sample_var) =
        (0.0, 0.0, 0.0, 0.0, 0.0);
    for (px, &refp) in reference.luminance.iter().enumerate() {
        let xs: Vec<f64> = images
            .iter()
            .map(|im| im.luminance_mean[px] as f64)
            .collect();
        let xbar = xs.iter().sum::<f64>() / r;
        for &x in &xs {
            mse_raw += (x - refp).powi(2);
            rel_mse += (x - refp).powi(2) / (refp * refp + REL_MSE_EPSILON);
        }
        if images.len() > 1 {
            variance += xs.iter().map(|x| (x - xbar).powi(2)).sum::<f64>() / (r - 1.0);
        }
        mean_err2 += (xbar - refp).powi(2);
        sample_var += images
            .iter()
            .map(|im| im.luminance_variance_of_mean(px))
            .sum::<f64>()
            / r;
    }
    mse_raw /= r * p;
    rel_mse /= r * p;
    mean_err2 /= p;
    sample_var /= p;
    let (variance, bias2) = if images.len() > 1 {
        let v = variance / p;
        (v, mean_err2 - v / r - reference.var_of_mean)
    } else {
        (f64::NAN, f64::NAN)
    };
    let mse = mse_raw - reference.var_of_mean;
    let rmse = mse.max(0.0).sqrt();
    let (predicted_mse, method) = if sampler.independent_samples() && spp >= 2 {
        (sample_var, "sample-variance")
    } else if !sampler.independent_samples() && images.len() > 1 {
        (variance, "replica-spread")
    } else {
        (f64::NAN, "none")
    };
    let predicted_rmse = predicted_mse.sqrt();
    Wave {
        sampler: sampler.name().to_string(),
        estimator: estimator.label(),
        replicas: images.len() as u32,
        spp,
        wall_seconds,
        cpu_seconds,
        gpu_seconds,
        mse_raw,
        ref_var: reference.var_of_mean,
        mse,
        rmse,
        rel_rmse: rmse / ref_mean,
        rel_mse,
        variance,
        bias2,
        predicted_rmse,
        predicted_rel_rmse: predicted_rmse / ref_mean,
        prediction_method: method.to_string(),
        efficiency: 1.0 / (mse * wall_seconds),
        rel_efficiency: 1.0 / (rel_mse * wall_seconds),
        resolved: mse >= reference.var_of_mean,
    }
}

/// Writes the CSV, the JSON and the two plots.
fn write_results(result: &ConvergeResult, opts: &ConvergeOptions, scene: &Scene) -> Result<()> {
    let dir = &opts.out_dir;
    let mut csv = COLUMNS.join(",");
    csv.push('\n');
    for w in &result.waves {
        csv.push_str(&w.csv_fields().join(","));
        csv.push('\n');
    }
    let csv_path = dir.join("converge.csv");
    std::fs::write(&csv_path, csv)
        .with_context(|| format!("cannot write {}", csv_path.display()))?;

    // serde_json writes non-finite numbers as null.
    let json = serde_json::json!({
        "scene": scene.name,
        "width": opts.width,
        "height": opts.height,
        "max_depth": opts.max_depth,
        "replicas": opts.replicas,
        "estimators": opts.estimators.iter().map(|e| e.label()).collect::<Vec<_>>(),
        "budget_seconds": opts.budget,
        "reference": result.reference_description,
        "allocation_bound": result.allocation_bounds,
        "rel_mse_epsilon": REL_MSE_EPSILON,
        "columns": COLUMNS,
        "waves": result.waves,
        "fits": result.fits,
        "gains": result.gains,
    });
    let json_path = dir.join("converge.json");
    std::fs::write(&json_path, serde_json::to_string_pretty(&json)?)
        .with_context(|| format!("cannot write {}", json_path.display()))?;

    // A curve is named by its sampler, and by its estimator too when the study has several.
    let several = opts.estimators.len() > 1;
    let name = |f: &Fit| match several {
        true => format!("{} {}", f.sampler, f.estimator),
        false => f.sampler.clone(),
    };
    let curves = |x: fn(&Wave) -> f64, slope: fn(&Fit) -> Option<f64>| -> Vec<plot::Curve> {
        result
            .fits
            .iter()
            .map(|f| plot::Curve {
                label: match slope(f) {
                    // A typographic minus sign, as in the axes' exponents.
                    Some(s) => format!(
                        "{} (slope {})",
                        name(f),
                        format!("{s:.2}").replace('-', "\u{2212}")
                    ),
                    None => name(f),
                },
                points: result
                    .waves
                    .iter()
                    .filter(|w| w.sampler == f.sampler && w.estimator == f.estimator)
                    .filter(|w| w.rmse > 0.0)
                    .map(|w| (x(w), w.rel_rmse))
                    .collect(),
            })
            .collect()
    };
    let title = |against: &str| {
        format!(
            "{} {}\u{d7}{}: relative RMSE against {against}",
            plot_scene_name(&scene.name),
            opts.width,
            opts.height
        )
    };
    plot::write(
        &plot::Plot {
            title: title("time"),
            x_label: "wall-clock time (s)".into(),
            y_label: "relative RMSE (luminance)".into(),
            curves: curves(|w| w.wall_seconds, |f| f.slope_seconds),
        },
        &dir.join("error_vs_seconds"),
    )?;
    plot::write(
        &plot::Plot {
            title: title("samples per pixel"),
            x_label: "samples per pixel".into(),
            y_label: "relative RMSE (luminance)".into(),
            curves: curves(|w| w.spp as f64, |f| f.slope_spp),
        },
        &dir.join("error_vs_spp"),
    )?;
    Ok(())
}

/// The scene as the plots' titles name it: a built-in scene by its name (`cornell-box
/// (built-in)`), a file by its stem (`scenes/room.glb` is `room`), not its whole path.
fn plot_scene_name(name: &str) -> String {
    if name.ends_with("(built-in)") {
        return name.to_string();
    }
    std::path::Path::new(name)
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| name.to_string())
}

#[cfg(test)]
mod tests {
    #[test]
    fn plot_titles_name_a_scene_by_its_name_or_its_file_stem() {
        use super::plot_scene_name as name;
        assert_eq!(name("cornell-box (built-in)"), "cornell-box (built-in)");
        assert_eq!(name("scenes/cornell-box.gltf"), "cornell-box");
        assert_eq!(name("models/deep/room.v2.glb"), "room.v2");
        assert_eq!(name("room"), "room");
    }
}
