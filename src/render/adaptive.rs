//! Adaptive sampling: `pathlab render --adaptive [pilot|threshold]` spends samples where the
//! per-pixel error is, in passes that give each pixel its own number of samples (the kernel's
//! per-pixel plan, `ADAPTIVE` in shaders/render/entry.wgsl; [`Renderer::planned_pass`]).
//!
//! The error that decides is the per-pixel relative error of the luminance,
//! e_i = s_i / (L̄_i + ε) ([`crate::stats::PixelStats::pixel_relative_errors`]), so the
//! allocation aims at what `--target-error p95:` and the relative MSE measure.
//!
//! # `pilot` (the default): unbiased
//! A pilot stage of [`pilot_spp`] uniform samples per pixel estimates the relative standard
//! deviation per sample, r_i = σ_i / L̄_i ([`pilot_weights`] says how dark pixels and
//! calm-looking ones are treated), and pixel i then takes n_i ∝ r_i samples in all, the
//! allocation that minimises the mean squared relative error for a given total (Lagrange:
//! minimise Σ r_i²/n_i subject to Σ n_i = N), at least the pilot's and [`MIN_COUNT`], with no
//! weight below [`WEIGHT_FLOOR`] of the mean. The pilot's samples are **kept**, and the mode
//! stays unbiased by never letting a pixel's count depend on its own samples: the image is a
//! checkerboard of two colours ([`colour`]), and a pixel's weight, its colour's normalisation
//! and its colour's budget are computed from the pilot samples of the *other* colour only
//! ([`CrossEstimates`]: the pooled sums of the other colour's pixels in its 3 × 3 and 9 × 9
//! neighbourhoods, so a pixel whose own few pilot samples missed a rare bright path is not
//! starved either). Pixels' samples are independent of one another's, so given the other
//! colour's pilot, pixel i's count is fixed and its mean is an ordinary mean of n_i independent
//! samples: unbiased, with its own sample variance as the error estimate (Kirk & Arvo's bias
//! comes from stopping on the samples being averaged, which this mode never does). (Until
//! 2026-12-24 the mode dropped the pilot instead and drew a fresh stage: an eighth of the
//! budget lost; measured in the README.) The counts grow in passes toward the goal: `--spp N`
//! is the mean per pixel, pilot included, for each colour (so it costs what a uniform N-spp
//! render costs); `--time` stops after the pass in flight; `--target-error` is turned into a
//! budget per colour before the final stage, from the other colour's pilot
//! ([`scale_for_target`]).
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
    /// Unbiased: a pilot stage decides each pixel's count from the other checkerboard
    /// colour's samples.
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
    /// Pilot samples per pixel (kept in the image by both modes).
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
            // Each colour of the checkerboard is allocated from the other colour's pilot
            // samples only, and keeps its own.
            let cross = cross_estimates(&pilot_stats);
            let weights = pilot_weights_from(&cross, &pilot_stats);
            let colours = colours(w as usize, h as usize);
            let floor = pilot as u64;
            // Per colour, the scale of the counts that spends the budget, or that the
            // prediction says the target needs, whichever is less.
            let scale_for = |c: usize| -> (Option<f64>, bool) {
                let spend = goal
                    .spp
                    .map(|n| scale_for_mean(&weights, &colours[c], floor, n as f64));
                let need = goal.target.map(|t| {
                    scale_for_target(&weights, &cross, &pilot_stats, &colours[c], floor, t)
                });
                match (spend, need) {
                    (Some(s), Some(n)) if n <= s => (Some(n), true),
                    (None, Some(n)) => (Some(n), true),
                    (s, _) => (s, false),
                }
            };
            let goals = [scale_for(0), scale_for(1)];
            log::debug!("adaptive pilot: count scales per colour {goals:?}");
            let by_target = goals.iter().all(|g| g.1);
            // Without a time limit the goal is known: one allocation (in passes of the room a
            // pass has); with one, the scale grows by half per pass until the time is up.
            let cap = |c: usize, m: f64| goals[c].0.map_or(m, |g| m.min(g));
            let mut scale = match goal.time {
                None => f64::MAX,
                Some(_) => 1.5 * floor as f64,
            };
            loop {
                let scales = [cap(0, scale), cap(1, scale)];
                let target = allocation(&weights, &colours, scales, floor);
                run_to(renderer, &mut counts, &target, &mut drawn)?;
                progress(counts.iter().sum::<u64>() / pixels as u64);
                let done = (0..2).all(|c| goals[c].0.is_some_and(|g| scale >= g));
                if done {
                    break if by_target {
                        StoppedBy::PredictedTarget
                    } else {
                        StoppedBy::SppLimit
                    };
                }
                if out_of_time(&start) {
                    break StoppedBy::TimeLimit;
                }
                scale = (scale * 1.5).max(scale + 8.0);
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

/// Radii of the two neighbourhoods the pilot mode pools (the pixels of the other colour in
/// them): 3 × 3 (the 4 edge neighbours) and 9 × 9 (40 or 41 pixels). Their relative variances
/// are combined by the geometric mean ([`pilot_weights`]).
pub const POOL_RADII: [usize; 2] = [1, 4];

/// Per pixel (x, y), `fold(acc, (x, y), (xx, yy))` over the pixels (xx, yy) of its
/// (2 `radius` + 1)² neighbourhood, clipped at the image's edges, from `init`.
fn neighbourhood<T: Copy>(
    (width, height): (usize, usize),
    radius: usize,
    init: T,
    fold: impl Fn(T, (usize, usize), (usize, usize)) -> T,
) -> Vec<T> {
    let mut out = Vec::with_capacity(width * height);
    for y in 0..height {
        for x in 0..width {
            let mut acc = init;
            for yy in y.saturating_sub(radius)..(y + radius + 1).min(height) {
                for xx in x.saturating_sub(radius)..(x + radius + 1).min(width) {
                    acc = fold(acc, (x, y), (xx, yy));
                }
            }
            out.push(acc);
        }
    }
    out
}

/// The colour of pixel (x, y) on the checkerboard the pilot mode allocates by: (x + y) mod 2.
pub fn colour(x: usize, y: usize) -> usize {
    (x + y) % 2
}

/// The pixel indices of each colour of a `width × height` image ([`colour`]).
pub fn colours(width: usize, height: usize) -> [Vec<usize>; 2] {
    let mut c = [Vec::new(), Vec::new()];
    for y in 0..height {
        for x in 0..width {
            c[colour(x, y)].push(y * width + x);
        }
    }
    c
}

/// What the pilot mode knows of a pixel when it allocates it: the pilot's luminance mean and
/// per-sample variance pooled over the pixels **of the other colour** in each of its
/// neighbourhoods ([`POOL_RADII`]; its own samples and its colour's are left out), and per
/// colour the other colour's mean luminance.
#[derive(Clone, Debug)]
pub struct CrossEstimates {
    /// Per radius of [`POOL_RADII`], per pixel: the pooled (mean, variance).
    pub pooled: [Vec<(f64, f64)>; 2],
    /// Index c: the mean luminance of the pixels of colour 1 − c.
    pub image_mean: [f64; 2],
    /// A neighbour of the other colour (right, left, below, above; the pixel itself in a 1 × 1
    /// image), whose own pilot statistics stand for the pixel's in [`scale_for_target`].
    pub partner: Vec<usize>,
}

/// The pilot's mean luminance and per-sample variance averaged over the pixels of the other
/// colour in each pixel's (2 `r` + 1)² neighbourhood (0 where there are none).
fn pooled_other(stats: &PixelStats, r: usize) -> Vec<(f64, f64)> {
    let (w, h) = (stats.width as usize, stats.height as usize);
    let mean: Vec<f64> = stats.luminance_mean.iter().map(|&m| m as f64).collect();
    let var: Vec<f64> = stats
        .luminance_variance
        .iter()
        .map(|&v| (v as f64).max(0.0))
        .collect();
    pooled_other_values(w, h, r, &mean)
        .into_iter()
        .zip(pooled_other_values(w, h, r, &var))
        .collect()
}

/// `values` averaged over the pixels of the other colour in each pixel's (2 `r` + 1)²
/// neighbourhood (0 where there are none: a 1-pixel-wide image in some rows).
fn pooled_other_values(w: usize, h: usize, r: usize, values: &[f64]) -> Vec<f64> {
    neighbourhood((w, h), r, (0.0, 0.0), |(s, k), (x, y), (xx, yy)| {
        if colour(xx, yy) != colour(x, y) {
            (s + values[yy * w + xx], k + 1.0)
        } else {
            (s, k)
        }
    })
    .into_iter()
    .map(|(s, k)| s / f64::max(k, 1.0))
    .collect()
}

/// [`CrossEstimates`] of a pilot.
pub fn cross_estimates(stats: &PixelStats) -> CrossEstimates {
    let (w, h) = (stats.width as usize, stats.height as usize);
    let mut partner = Vec::with_capacity(w * h);
    let mut totals = [(0.0, 0.0); 2];
    for y in 0..h {
        for x in 0..w {
            let i = y * w + x;
            partner.push(if x + 1 < w {
                i + 1
            } else if x > 0 {
                i - 1
            } else if y + 1 < h {
                i + w
            } else if y > 0 {
                i - w
            } else {
                i
            });
            let t = &mut totals[colour(x, y)];
            *t = (t.0 + stats.luminance_mean[i] as f64, t.1 + 1.0);
        }
    }
    let avg = |(s, k): (f64, f64)| if k > 0.0 { s / k } else { 0.0 };
    CrossEstimates {
        pooled: POOL_RADII.map(|r| pooled_other(stats, r)),
        image_mean: [avg(totals[1]), avg(totals[0])],
        partner,
    }
}

/// Pixels darker than this fraction of the image's mean luminance count as that dark in the
/// pilot mode's weights: the denominator is sqrt(L̄_i² + (k L̄)²), as the relative MSE of
/// `pathlab converge` and `ab.py` weighs pixels (their ε = 1e-4 is (0.074 L̄)² on the Cornell
/// box). With the per-pixel error's tiny ε instead, near-black pixels drew samples nobody sees:
/// the best allocation the Cornell box's 4096-spp variances allow gained 1.07× over uniform
/// with it, 1.16× with this.
pub const DARK_FRACTION: f64 = 0.1;

/// The pilot mode's weights, normalised to mean 1 within each colour: r_i = (ρ_i,1 ρ_i,2)^¼,
/// the geometric mean of the relative standard deviations of pixel i's two neighbourhoods
/// ([`CrossEstimates`]), each ρ = (σ² + (c L̄_i)²) / (L̄_i² + (k L̄)²) with σ², L̄_i that
/// neighbourhood's pooled variance and mean and L̄ the other colour's mean luminance, c =
/// [`PRIOR_RELATIVE_SIGMA`], k = [`DARK_FRACTION`]; floored at [`WEIGHT_FLOOR`] of the colour's
/// mean (all 1 where a colour's neighbours show no variance). A pixel's weight depends only on
/// the other colour's pilot samples. The small neighbourhood follows small noisy features (a
/// glossy highlight), the large one steadies heavy-tailed pixels whose few pilot samples
/// missed the rare bright path; measured in the README ("Adaptive sampling").
pub fn pilot_weights(stats: &PixelStats) -> Vec<f64> {
    pilot_weights_from(&cross_estimates(stats), stats)
}

fn pilot_weights_from(cross: &CrossEstimates, stats: &PixelStats) -> Vec<f64> {
    let (w, h) = (stats.width as usize, stats.height as usize);
    let mut weights = vec![0.0; w * h];
    for (c, pixels) in colours(w, h).iter().enumerate() {
        let dark = DARK_FRACTION * cross.image_mean[c].max(0.0);
        let r: Vec<f64> = pixels
            .iter()
            .map(|&i| {
                let rho = |&(m, v): &(f64, f64)| {
                    let prior = PRIOR_RELATIVE_SIGMA * m;
                    (v + prior * prior) / (m * m + dark * dark)
                };
                let r = (rho(&cross.pooled[0][i]) * rho(&cross.pooled[1][i])).powf(0.25);
                if r.is_finite() {
                    r
                } else {
                    0.0
                }
            })
            .collect();
        for (&i, r) in pixels.iter().zip(normalised_with_floor(r)) {
            weights[i] = r;
        }
    }
    weights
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

/// Each pixel's total count (pilot included) for count scales `scales` (one per colour):
/// pixel i of colour c gets max(`floor`, [`MIN_COUNT`], round(scales[c] · w_i)).
pub fn allocation(
    weights: &[f64],
    colours: &[Vec<usize>; 2],
    scales: [f64; 2],
    floor: u64,
) -> Vec<u64> {
    let mut counts = vec![0; weights.len()];
    for (c, pixels) in colours.iter().enumerate() {
        for &i in pixels {
            counts[i] = count_at(weights[i], scales[c], floor);
        }
    }
    counts
}

fn count_at(weight: f64, scale: f64, floor: u64) -> u64 {
    ((scale * weight).round().min(u32::MAX as f64) as u64).max(floor.max(MIN_COUNT as u64))
}

/// The least count scale (bisection, up to 2^24) at which `reached` holds; `reached` must stay
/// true as the scale grows.
fn least_scale(mut reached: impl FnMut(f64) -> bool) -> f64 {
    let (mut lo, mut hi) = (0.0, 1.0);
    while !reached(hi) && hi < (1u64 << 24) as f64 {
        lo = hi;
        hi *= 2.0;
    }
    for _ in 0..50 {
        let mid = 0.5 * (lo + hi);
        if reached(mid) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    hi
}

/// The count scale at which the pixels `pixels` (one colour) take a mean of `mean` samples,
/// pilot included.
pub fn scale_for_mean(weights: &[f64], pixels: &[usize], floor: u64, mean: f64) -> f64 {
    let k = pixels.len().max(1) as f64;
    least_scale(|s| {
        let total: u64 = pixels.iter().map(|&i| count_at(weights[i], s, floor)).sum();
        total as f64 / k >= mean
    })
}

/// The count scale at which the pilot predicts `target` is met on the pixels `pixels` (one
/// colour): pixel i with n_i samples is predicted to have the mean and per-sample variance
/// σ_j² of its partner j in the pilot ([`CrossEstimates::partner`], a neighbour of the other
/// colour, so that the prediction, like the weights, leaves the colour's own samples out, and
/// keeps the spread of single pixels that a pooled figure would smooth away and so promise too
/// small a percentile), hence the variance of its mean σ_j² / n_i, and the figure of `target`
/// is evaluated on those pixels as an image of their own.
pub fn scale_for_target(
    weights: &[f64],
    cross: &CrossEstimates,
    pilot: &PixelStats,
    pixels: &[usize],
    floor: u64,
    target: TargetError,
) -> f64 {
    let mut predicted = PixelStats::zeros(pixels.len() as u32, 1, 0);
    for (k, &i) in pixels.iter().enumerate() {
        let j = cross.partner[i];
        predicted.luminance_mean[k] = pilot.luminance_mean[j];
        predicted.luminance_variance[k] = pilot.luminance_variance[j];
        predicted.mean[k] = pilot.mean[j];
        predicted.variance[k] = pilot.variance[j];
    }
    least_scale(|s| {
        let counts: Vec<u64> = pixels
            .iter()
            .map(|&i| count_at(weights[i], s, floor))
            .collect();
        predicted.n = counts.iter().sum::<u64>() / counts.len().max(1) as u64;
        predicted.counts = Some(counts);
        target.metric.of(&predicted) <= target.value
    })
}

/// Each pixel's filtered relative error: the largest per-pixel relative error in its 3 × 3
/// neighbourhood (what the threshold mode compares with its threshold).
pub fn filtered_errors(stats: &PixelStats) -> Vec<f64> {
    let size = (stats.width as usize, stats.height as usize);
    let e = stats.pixel_relative_errors();
    neighbourhood(size, 1, 0f64, |m, _, (xx, yy)| m.max(e[yy * size.0 + xx]))
}
