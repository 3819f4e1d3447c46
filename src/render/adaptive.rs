//! Adaptive sampling: `pathlab render --adaptive [pilot|threshold]` spends samples where the
//! per-pixel error is, in passes that give each pixel its own number of samples (the kernel's
//! per-pixel plan, `ADAPTIVE` in shaders/render/entry.wgsl; [`Renderer::planned_pass`]).
//!
//! The error that decides is the per-pixel relative error of the luminance,
//! e_i = s_i / (L̄_i + ε) ([`crate::stats::PixelStats::pixel_relative_errors`]), so the
//! allocation aims at what `--target-error p95:` and the relative MSE measure.
//!
//! # `pilot` (the default): unbiased
//! A pilot stage of [`pilot_spp`] uniform samples per pixel estimates each pixel's relative
//! standard deviation per sample, r_i = σ_i / L̄_i ([`pilot_weights`] says how dark pixels and
//! calm-looking ones are treated), from its 5 × 5 neighbourhood (pooled
//! sums: 25 times the samples, so a pixel whose few pilot samples missed a rare bright path
//! is not starved). The pilot's samples are then **dropped**, and a fresh stage (another seed)
//! gives pixel i n_i ∝ r_i samples, the allocation that minimises the mean squared relative
//! error for a given total (Lagrange: minimise Σ r_i²/n_i subject to Σ n_i = N). Every n_i is at least
//! [`MIN_COUNT`] and every weight at least [`WEIGHT_FLOOR`] of the mean weight. Because the
//! counts are fixed before any of the samples they average is drawn, each pixel's mean is an
//! ordinary N-sample mean of independent samples: unbiased, with its own sample variance as the
//! error estimate (Kirk & Arvo's bias comes from stopping on the samples being averaged, which
//! this mode never does). The counts grow in passes toward the goal: `--spp N` is the mean
//! budget per pixel, pilot included (so it costs what a uniform N-spp render costs);
//! `--time` stops after the pass in flight; `--target-error` is turned into a budget before
//! the final stage, from the pilot's prediction of each pixel's error at its allocation, so
//! that it too depends on the pilot only.
//!
//! # `threshold`: Cycles' noise threshold, biased
//! The pilot's samples are kept. After each pass a pixel stays active while the largest e_j in
//! its 3 × 3 neighbourhood (the filtered error: a converged pixel next to a noisy one keeps
//! sampling, so that noise does not end at a hard edge) is above the threshold; active pixels
//! take half as many more samples (at least 8) in the next pass. The threshold is
//! `--target-error`'s value, or without one it starts at the median filtered error and halves
//! whenever every pixel is below it, so that the mode can fill a `--time` or `--spp` budget.
//! A pixel stops on the very samples it averages, and e_i is smaller where the sample mean
//! happens to be high, so bright outcomes stop early: biased, as Kirk & Arvo (1991) showed for
//! any such rule. `pathlab converge --adaptive` measures that bias (its `bias2` column).
//!
//! Both modes need independent samples (the per-sample variance must estimate the error of the
//! mean): `--sampler independent`.

use super::target::{StoppedBy, TargetError};
use super::{RenderReport, Renderer};
use crate::stats::PixelStats;
use anyhow::{bail, Result};
use std::time::{Duration, Instant};

/// How an adaptive render distributes its samples (see the module documentation).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, clap::ValueEnum)]
pub enum AdaptiveMode {
    /// Unbiased: a pilot stage decides each pixel's count and is left out of the image.
    #[default]
    Pilot,
    /// Biased (Cycles' noise threshold): pixels stop when their filtered error is below a
    /// threshold.
    Threshold,
}

impl AdaptiveMode {
    pub fn name(self) -> &'static str {
        match self {
            AdaptiveMode::Pilot => "pilot",
            AdaptiveMode::Threshold => "threshold",
        }
    }

    /// Whether the mode's pixel means are unbiased.
    pub fn unbiased(self) -> bool {
        self == AdaptiveMode::Pilot
    }
}

/// Fewest samples any pixel gets in the final image (two give a variance estimate).
pub const MIN_COUNT: u32 = 2;

/// No pixel's weight in the pilot mode's allocation is below this fraction of the mean weight:
/// a pixel whose pilot saw no variance still converges, at a cost of at most this fraction of
/// the budget.
pub const WEIGHT_FLOOR: f64 = 0.125;

/// Pilot samples per pixel for a mean budget of `spp` (`None`: a time or error goal): an
/// eighth of the budget, between 8 and 64, in whole workgroups of 8.
pub fn pilot_spp(spp: Option<u64>) -> u32 {
    let p = spp.map_or(16, |n| n / 8).clamp(8, 64) as u32;
    p / 8 * 8
}

/// The relative standard deviation per sample the pilot mode assumes at least in every pixel
/// (a prior: path-traced pixels whose few pilot samples look calm often hide rare bright
/// paths, and a weight near zero would leave them with a handful of samples).
pub const PRIOR_RELATIVE_SIGMA: f64 = 0.5;

/// When an adaptive render stops: at a mean of `spp` samples per pixel (all stages included),
/// after `time`, or at `target`, whichever comes first (at least one must be given).
#[derive(Clone, Copy, Debug, Default)]
pub struct AdaptiveGoal {
    pub spp: Option<u64>,
    pub time: Option<Duration>,
    pub target: Option<TargetError>,
}

/// What an adaptive render did.
#[derive(Clone, Debug)]
pub struct AdaptiveOutcome {
    pub mode: AdaptiveMode,
    /// `spp` is the image's mean count per pixel; `seconds` include the pilot.
    pub report: RenderReport,
    /// Pilot samples per pixel (dropped from the image in the pilot mode, kept in threshold).
    pub pilot_spp: u32,
    /// Every sample drawn, all stages, over the pixel count: the cost in uniform spp.
    pub cost_spp: f64,
    /// The fewest and most samples of a pixel in the image.
    pub min_count: u64,
    pub max_count: u64,
    pub stopped_by: StoppedBy,
    /// The target's figure at the end, when a target was given.
    pub reached: Option<f64>,
    /// The last threshold (threshold mode).
    pub threshold: Option<f64>,
}

/// Refuses what an adaptive render cannot do, before anything is built.
pub fn check(sampler: crate::sampler::SamplerKind, goal: &AdaptiveGoal) -> Result<()> {
    if !sampler.independent_samples() {
        bail!(
            "--adaptive needs independent samples (it reads each pixel's error from its own \
             sample variance): use --sampler independent, not {}",
            sampler.name()
        );
    }
    if goal.spp.is_none() && goal.time.is_none() && goal.target.is_none() {
        bail!("an adaptive render needs a goal: --spp, --time or --target-error");
    }
    Ok(())
}

/// Renders adaptively with `mode` toward `goal`; the image is then `renderer.sums()`. The
/// renderer must come from [`Renderer::adaptive`] and have rendered nothing yet.
pub fn render_adaptive(
    renderer: &mut Renderer,
    mode: AdaptiveMode,
    goal: AdaptiveGoal,
    mut progress: impl FnMut(u64),
) -> Result<AdaptiveOutcome> {
    check(renderer.features.sampler, &goal)?;
    let (w, h) = renderer.size();
    let pixels = w as usize * h as usize;
    let start = Instant::now();
    let gpu_start = renderer.gpu_seconds();
    let budget = goal.spp.map(|n| n as f64 * pixels as f64);
    let out_of_time = |t0: &Instant| goal.time.is_some_and(|t| t0.elapsed() >= t);
    let mut drawn = 0f64;
    let mut counts = vec![0u64; pixels];

    // The pilot stage: uniform.
    let pilot = pilot_spp(goal.spp).min(goal.spp.unwrap_or(u64::MAX).max(1) as u32);
    run_to(
        renderer,
        &mut counts,
        &vec![pilot as u64; pixels],
        &mut drawn,
    )?;
    progress(pilot as u64);
    let pilot_stats = renderer.sums()?.stats();

    let mut threshold = None;
    let mut reached = None;
    let stopped_by = match mode {
        AdaptiveMode::Pilot => {
            let weights = pilot_weights(&pilot_stats);
            // The final stage: another stream, the pilot left out.
            let seed = renderer.base_params.seed ^ 0x9E37_79B9;
            renderer.restart_with_seed(seed)?;
            counts.fill(0);
            // The final stage's mean count: what the budget leaves, or what the pilot predicts
            // the target needs, whichever is less.
            let left = budget.map(|b| ((b - drawn) / pixels as f64).max(0.0));
            let need = goal
                .target
                .map(|t| budget_for_target(&weights, &pilot_stats, t));
            log::debug!("adaptive pilot: the target needs a mean of {need:?} spp, the budget leaves {left:?}");
            let (goal_mean, by_target) = match (left, need) {
                (Some(l), Some(n)) if n <= l => (Some(n), true),
                (None, Some(n)) => (Some(n), true),
                (l, _) => (l, false),
            };
            // Without a time limit the goal is known: one allocation (in passes of the room
            // a pass has); with one, counts grow by half per pass until the time is up.
            let mut mean = match goal.time {
                None => goal_mean.unwrap_or(8.0),
                Some(_) => 8f64.min(goal_mean.unwrap_or(f64::MAX)),
            };
            loop {
                run_to(
                    renderer,
                    &mut counts,
                    &allocation(&weights, mean),
                    &mut drawn,
                )?;
                progress(counts.iter().sum::<u64>() / pixels as u64);
                if goal_mean.is_some_and(|g| mean >= g) {
                    break if by_target {
                        StoppedBy::PredictedTarget
                    } else {
                        StoppedBy::SppLimit
                    };
                }
                if out_of_time(&start) {
                    break StoppedBy::TimeLimit;
                }
                mean = (mean * 1.5).max(mean + 8.0);
                if let Some(g) = goal_mean {
                    mean = mean.min(g);
                }
            }
        }
        AdaptiveMode::Threshold => {
            let fixed = goal.target.map(|t| t.value);
            let mut stats = pilot_stats;
            let mut tau = fixed.unwrap_or_else(|| {
                let mut e = filtered_errors(&stats);
                crate::stats::nearest_rank_quantile(&mut e, 0.5)
            });
            let stopped_by = loop {
                if let Some(t) = goal.target {
                    if t.metric.of(&stats) <= t.value {
                        break StoppedBy::Target;
                    }
                }
                if out_of_time(&start) {
                    break StoppedBy::TimeLimit;
                }
                if budget.is_some_and(|b| drawn >= b) {
                    break StoppedBy::SppLimit;
                }
                let errors = filtered_errors(&stats);
                let mut target: Vec<u64> = counts
                    .iter()
                    .zip(&errors)
                    .map(|(&n, &e)| if e <= tau { n } else { n + (n / 2).max(8) })
                    .collect();
                if target == counts {
                    // Every pixel is below the threshold: a fixed one is reached, else it
                    // halves (at least down to the median error, so one step can be many).
                    if fixed.is_some() {
                        break StoppedBy::Converged;
                    }
                    let mut e = errors;
                    tau = (0.5 * tau).min(crate::stats::nearest_rank_quantile(&mut e, 0.5));
                    if tau.is_nan() || tau <= 0.0 {
                        break StoppedBy::Converged;
                    }
                    continue;
                }
                // The last pass takes the budget's rest, shared in proportion to what each
                // pixel wanted.
                let mut last = false;
                if let Some(b) = budget {
                    let want: f64 = target
                        .iter()
                        .zip(&counts)
                        .map(|(t, n)| (t - n) as f64)
                        .sum();
                    let left = b - drawn;
                    if want > left {
                        let k = (left / want).max(0.0);
                        for (t, &n) in target.iter_mut().zip(&counts) {
                            *t = n + ((*t - n) as f64 * k).floor() as u64;
                        }
                        last = true;
                    }
                }
                log::debug!(
                    "adaptive threshold {tau:.4}: {} of {pixels} pixels active, {:.1} spp drawn",
                    target.iter().zip(&counts).filter(|(t, n)| t > n).count(),
                    drawn / pixels as f64
                );
                run_to(renderer, &mut counts, &target, &mut drawn)?;
                progress(counts.iter().sum::<u64>() / pixels as u64);
                if last {
                    break StoppedBy::SppLimit;
                }
                stats = renderer.sums()?.stats();
            };
            threshold = Some(tau);
            stopped_by
        }
    };
    let sums = renderer.sums()?;
    let stats = sums.stats();
    if let Some(t) = goal.target {
        reached = Some(t.metric.of(&stats));
    }
    renderer.read_counters()?;
    let image_counts: Vec<u64> = (0..pixels).map(|i| sums.count(i)).collect();
    Ok(AdaptiveOutcome {
        mode,
        report: RenderReport {
            spp: sums.n,
            seconds: start.elapsed().as_secs_f64(),
            compile_seconds: renderer.compile_seconds,
            rays: renderer.rays,
            dropped_samples: renderer.dropped,
            gpu_seconds: gpu_start.zip(renderer.gpu_seconds()).map(|(s, t)| t - s),
        },
        pilot_spp: pilot,
        cost_spp: drawn / pixels as f64,
        min_count: image_counts.iter().copied().min().unwrap_or(0),
        max_count: image_counts.iter().copied().max().unwrap_or(0),
        stopped_by,
        reached,
        threshold,
    })
}

/// Passes that bring every pixel from `counts` to `target` samples (each at most the
/// renderer's room per pass), counting what is drawn.
fn run_to(
    renderer: &mut Renderer,
    counts: &mut [u64],
    target: &[u64],
    drawn: &mut f64,
) -> Result<()> {
    loop {
        let room = renderer.planned_room() as u64;
        let plan: Vec<[u32; 2]> = counts
            .iter()
            .zip(target)
            .map(|(&n, &t)| [n as u32, t.saturating_sub(n).min(room) as u32])
            .collect();
        let taken: u64 = plan.iter().map(|p| p[1] as u64).sum();
        if taken == 0 {
            return Ok(());
        }
        if counts
            .iter()
            .zip(target)
            .any(|(&n, &t)| n.max(t) > crate::render::MAX_SPP - 1)
        {
            bail!("more than 2^32 samples per pixel are not supported");
        }
        renderer.planned_pass(&plan)?;
        for (n, p) in counts.iter_mut().zip(&plan) {
            *n += p[1] as u64;
        }
        *drawn += taken as f64;
    }
}

/// Radius of the neighbourhood the pilot mode pools: 5 × 5 pixels.
pub const POOL_RADIUS: usize = 2;

/// `fold` of `values` over each pixel's (2 `radius` + 1)² neighbourhood, clipped at the image's
/// edges, from `init`.
fn neighbourhood<T: Copy>(
    (width, height): (usize, usize),
    radius: usize,
    values: &[f64],
    init: T,
    fold: impl Fn(T, f64) -> T,
) -> Vec<T> {
    let mut out = Vec::with_capacity(values.len());
    for y in 0..height {
        for x in 0..width {
            let mut acc = init;
            for yy in y.saturating_sub(radius)..(y + radius + 1).min(height) {
                for xx in x.saturating_sub(radius)..(x + radius + 1).min(width) {
                    acc = fold(acc, values[yy * width + xx]);
                }
            }
            out.push(acc);
        }
    }
    out
}

/// The sums of `values` over each pixel's (2 [`POOL_RADIUS`] + 1)² neighbourhood, with the
/// neighbour count.
fn pooled(width: usize, height: usize, values: &[f64]) -> Vec<(f64, f64)> {
    neighbourhood(
        (width, height),
        POOL_RADIUS,
        values,
        (0.0, 0.0),
        |(s, k), v| (s + v, k + 1.0),
    )
}

/// Pixels darker than this fraction of the image's mean luminance count as that dark in the
/// pilot mode's weights: the denominator is sqrt(L̄_i² + (k L̄)²), as the relative MSE of
/// `pathlab converge` and `ab.py` weighs pixels (their ε = 1e-4 is (0.074 L̄)² on the Cornell
/// box). With the per-pixel error's tiny ε instead, near-black pixels drew samples nobody sees:
/// the best allocation the Cornell box's 4096-spp variances allow gained 1.07× over uniform
/// with it, 1.16× with this.
pub const DARK_FRACTION: f64 = 0.1;

/// The pilot mode's weights, normalised to mean 1: r_i = sqrt(σ_i² + (c L̄_i)²) /
/// sqrt(L̄_i² + (k L̄)²) from pixel i's 5 × 5 neighbourhood (pooled variance and mean), c =
/// [`PRIOR_RELATIVE_SIGMA`], k = [`DARK_FRACTION`], floored at [`WEIGHT_FLOOR`] of the mean
/// (all 1 when no pixel has any variance).
pub fn pilot_weights(stats: &PixelStats) -> Vec<f64> {
    let (w, h) = (stats.width as usize, stats.height as usize);
    let dark = DARK_FRACTION * stats.mean_luminance().max(0.0);
    let var: Vec<f64> = stats.luminance_variance.iter().map(|&v| v as f64).collect();
    let mean: Vec<f64> = stats.luminance_mean.iter().map(|&m| m as f64).collect();
    let var = pooled(w, h, &var);
    let mean = pooled(w, h, &mean);
    let r: Vec<f64> = var
        .iter()
        .zip(&mean)
        .map(|(&(v, k), &(m, _))| {
            let (v, m) = ((v / k).max(0.0), m / k);
            let prior = PRIOR_RELATIVE_SIGMA * m;
            let r = (v + prior * prior).sqrt() / (m * m + dark * dark).sqrt();
            if r.is_finite() {
                r
            } else {
                0.0
            }
        })
        .collect();
    normalised_with_floor(r)
}

/// `r` scaled to mean 1 after raising every value to at least [`WEIGHT_FLOOR`] of the mean
/// (all 1 when the mean is 0).
fn normalised_with_floor(mut r: Vec<f64>) -> Vec<f64> {
    let n = r.len().max(1) as f64;
    let m = r.iter().sum::<f64>() / n;
    if !(m > 0.0 && m.is_finite()) {
        return vec![1.0; r.len()];
    }
    for v in &mut r {
        *v = v.max(WEIGHT_FLOOR * m);
    }
    let m = r.iter().sum::<f64>() / n;
    r.iter().map(|v| v / m).collect()
}

/// Counts of a mean of about `mean` samples per pixel in proportion to `weights` (mean 1): pixel
/// i gets max([`MIN_COUNT`], round(mean · w_i)).
pub fn allocation(weights: &[f64], mean: f64) -> Vec<u64> {
    weights
        .iter()
        .map(|&w| ((mean * w).round() as u64).max(MIN_COUNT as u64))
        .collect()
}

/// The mean final-stage count at which the pilot predicts `target` is met: pixel i with n_i
/// samples has the predicted variance of its mean σ̂_i² / n_i (σ̂ the pilot's own in that pixel,
/// as the final figure will use the final stage's own; pooled ones spread a light's edge into
/// its dark neighbours and asked 100 times the samples), and the figure of `target` is
/// evaluated on those. Bisection over the mean, up to 2^24.
pub fn budget_for_target(weights: &[f64], pilot: &PixelStats, target: TargetError) -> f64 {
    // The pilot's statistics with the allocated counts: the figure is then the one the final
    // image is judged by (`ErrorMetric::of`), on the pilot's variances.
    let mut predicted = pilot.clone();
    let mut figure = |m: f64| -> f64 {
        predicted.counts = Some(allocation(weights, m));
        target.metric.of(&predicted)
    };
    let (mut lo, mut hi) = (1.0, 2.0);
    while figure(hi) > target.value && hi < (1u64 << 24) as f64 {
        lo = hi;
        hi *= 2.0;
    }
    for _ in 0..40 {
        let mid = 0.5 * (lo + hi);
        if figure(mid) > target.value {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    hi
}

/// Each pixel's filtered relative error: the largest per-pixel relative error in its 3 × 3
/// neighbourhood (what the threshold mode compares with its threshold).
pub fn filtered_errors(stats: &PixelStats) -> Vec<f64> {
    let size = (stats.width as usize, stats.height as usize);
    neighbourhood(size, 1, &stats.pixel_relative_errors(), 0f64, f64::max)
}
