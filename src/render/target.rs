//! The stopping rule of `pathlab render --target-error p95:1%`: [`render_to_target`] renders in
//! chunks of doubling samples per pixel (4, 8, 16, …), reads the f64 sums after each chunk and
//! stops as soon as the chosen error figure of the image is at or below the target, or when the
//! spp or time limit is hit first. The figures ([`ErrorMetric`]): `rms`, the RMS of the
//! per-pixel standard errors over the mean luminance
//! ([`crate::stats::PixelStats::relative_std_error`]), and a quantile over pixels of the
//! per-pixel relative error (`median`, `p95`, any `pNN`;
//! [`crate::stats::PixelStats::relative_error_quantile`]). A bare value (`1%`) means
//! [`ErrorMetric::DEFAULT`], `p95`: it says what a user reads into "1%" (95% of the pixels are
//! within 1% of their own value, one standard error), while the RMS over the mean luminance
//! lets dark regions stay noisy (their error is small next to the image's mean) and is moved
//! most by the brightest noisy pixels. On the Cornell box p95 is the stricter of the two (see
//! the README), so a bare target asks for more samples than it did when it meant `rms`.
//!
//! The estimate is the per-sample variance divided by n, which is the
//! variance of the mean only for independent samples: samplers whose samples are not independent
//! ([`SamplerKind::independent_samples`] false: stratified, lhs, sobol, fixed, grid) are refused,
//! since their per-sample variance overstates (or, for `fixed`, misrepresents) the error of the
//! mean; `pathlab converge` measures them with independent replicas.

use super::{RenderReport, Renderer, Stop};
use crate::sampler::SamplerKind;
use anyhow::{bail, Result};
use std::time::{Duration, Instant};

/// Parses `1%` (a percentage) or `0.01` (a fraction) into a fraction in (0, 1).
pub fn parse_target_error(s: &str) -> Result<f64> {
    parse_fraction(s).map_err(|why| anyhow::anyhow!("--target-error `{s}`: {why}"))
}

/// [`parse_target_error`]'s value, or why it is refused.
fn parse_fraction(s: &str) -> std::result::Result<f64, &'static str> {
    let t = s.trim();
    let value = match t.strip_suffix('%') {
        Some(p) => p.trim().parse::<f64>().map(|v| v / 100.0),
        None => t.parse::<f64>(),
    }
    .map_err(|_| "expected a percentage (1%) or a fraction (0.01)")?;
    if !(value > 0.0 && value < 1.0) {
        return Err("must be above 0 and below 100%");
    }
    Ok(value)
}

/// Which image error figure a target names.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ErrorMetric {
    /// RMS over pixels of the standard errors, over the mean luminance (`rms:`).
    Rms,
    /// This quantile (0 < q < 1) over pixels of the per-pixel relative error (`median:` is 0.5,
    /// `p95:` is 0.95).
    Quantile(f64),
}

impl ErrorMetric {
    /// What a bare `--target-error 1%` means: the 95th percentile of the per-pixel error.
    pub const DEFAULT: ErrorMetric = ErrorMetric::Quantile(0.95);

    /// `rms`, `median` or `pNN` (as it is written on the command line).
    pub fn name(self) -> String {
        match self {
            ErrorMetric::Rms => "rms".to_string(),
            ErrorMetric::Quantile(0.5) => "median".to_string(),
            ErrorMetric::Quantile(q) => format!("p{}", 100.0 * q),
        }
    }

    /// What the figure is, in words.
    pub fn describe(self) -> String {
        match self {
            ErrorMetric::Rms => "rms of the per-pixel standard errors over the mean".to_string(),
            ErrorMetric::Quantile(0.5) => "median of the per-pixel relative error".to_string(),
            ErrorMetric::Quantile(q) => {
                format!("{}th percentile of the per-pixel relative error", 100.0 * q)
            }
        }
    }

    /// This figure of `stats`.
    pub fn of(self, stats: &crate::stats::PixelStats) -> f64 {
        match self {
            ErrorMetric::Rms => stats.relative_std_error(),
            ErrorMetric::Quantile(q) => stats.relative_error_quantile(q),
        }
    }
}

/// A parsed `--target-error`: which figure, and the fraction it must reach.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TargetError {
    pub metric: ErrorMetric,
    /// In (0, 1).
    pub value: f64,
}

/// Parses `--target-error`: `[METRIC:]VALUE` with METRIC `rms`, `median` or `pNN` (0 < NN <
/// 100, e.g. `p95`, `p99.9`) and VALUE as [`parse_target_error`] reads it; no METRIC means
/// [`ErrorMetric::DEFAULT`].
pub fn parse_target(s: &str) -> Result<TargetError> {
    let (metric, value) = match s.split_once(':') {
        None => (ErrorMetric::DEFAULT, s),
        Some((name, value)) => {
            let name = name.trim();
            let metric = match name.to_ascii_lowercase().as_str() {
                "rms" => ErrorMetric::Rms,
                "median" => ErrorMetric::Quantile(0.5),
                lower => {
                    let percent = lower
                        .strip_prefix('p')
                        .and_then(|p| p.parse::<f64>().ok())
                        .ok_or_else(|| {
                            anyhow::anyhow!(
                                "--target-error `{s}`: unknown error figure `{name}` (expected \
                                 rms, median or pNN, e.g. p95)"
                            )
                        })?;
                    if !(percent > 0.0 && percent < 100.0) {
                        bail!(
                            "--target-error `{s}`: percentile `{name}` must be above p0 and \
                             below p100"
                        );
                    }
                    ErrorMetric::Quantile(percent / 100.0)
                }
            };
            (metric, value)
        }
    };
    let value =
        parse_fraction(value).map_err(|why| anyhow::anyhow!("--target-error `{s}`: {why}"))?;
    Ok(TargetError { metric, value })
}

/// Which rule ended a [`render_to_target`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StoppedBy {
    Target,
    SppLimit,
    TimeLimit,
    /// Every pixel's filtered error is below the threshold (`--adaptive threshold`).
    Converged,
    /// The budget the pilot predicted for the target (`--adaptive pilot`: decided before the
    /// final stage, so the figure reached is near the target, not at or below it).
    PredictedTarget,
    /// SIGINT or SIGTERM (a render with `--checkpoint`).
    Interrupted,
}

impl StoppedBy {
    pub fn describe(self) -> &'static str {
        match self {
            StoppedBy::Target => "the target error",
            StoppedBy::SppLimit => "the --spp limit",
            StoppedBy::TimeLimit => "the --time limit",
            StoppedBy::Converged => "every pixel reaching the threshold",
            StoppedBy::PredictedTarget => "the budget the pilot predicted for the target",
            StoppedBy::Interrupted => "a signal",
        }
    }
}

/// What a render to a target error did.
#[derive(Clone, Debug)]
pub struct TargetOutcome {
    pub report: RenderReport,
    pub target: TargetError,
    /// The target's figure at the end.
    pub reached: f64,
    pub stopped_by: StoppedBy,
}

/// Without --spp or --time a target render stops here at the latest.
pub const TARGET_DEFAULT_MAX_SPP: u64 = 1 << 16;

/// Refuses samplers whose per-sample variance does not predict the error of the mean.
pub fn check_target_sampler(sampler: SamplerKind) -> Result<()> {
    if !sampler.independent_samples() {
        bail!(
            "--target-error needs independent samples: with --sampler {} the per-sample variance \
             does not estimate the error of the mean (use --sampler independent, or measure this \
             sampler's error with `pathlab converge`, which uses independent replicas)",
            sampler.name()
        );
    }
    Ok(())
}

/// Renders in doubling chunks until the target's error figure is at most its value or `limit`
/// (spp, time; [`TARGET_DEFAULT_MAX_SPP`] when neither is set) ends it.
pub fn render_to_target(
    renderer: &mut Renderer,
    target: TargetError,
    limit: Stop,
    mut progress: impl FnMut(u64),
) -> Result<TargetOutcome> {
    check_target_sampler(renderer.features.sampler)?;
    let max_spp = match (limit.spp, limit.time) {
        (Some(n), _) => n,
        (None, Some(_)) => u64::MAX,
        (None, None) => TARGET_DEFAULT_MAX_SPP,
    };
    let start = Instant::now();
    let mut seconds = 0.0;
    loop {
        let done = renderer.samples_done();
        // Chunks end at 4, 8, 16, … spp: a render resumed inside a chunk ends it where the
        // uninterrupted one did.
        let next = if done < 4 {
            4
        } else {
            (done + 1).next_power_of_two()
        }
        .min(max_spp);
        let time = limit.time.map(|t| {
            t.saturating_sub(start.elapsed())
                .max(Duration::from_millis(1))
        });
        let mut report = renderer.render(
            Stop {
                spp: Some(next),
                time,
            },
            &mut progress,
        )?;
        seconds += report.seconds;
        // Read without folding: a fold here would split the GPU's sums where a resumed render
        // (`--resume`) does not, and change the image's rounding.
        let reached = target.metric.of(&renderer.peek_sums()?.stats());
        let stopped_by = if renderer.interrupted() {
            Some(StoppedBy::Interrupted)
        } else if reached <= target.value {
            Some(StoppedBy::Target)
        } else if renderer.samples_done() >= max_spp {
            Some(StoppedBy::SppLimit)
        } else if limit.time.is_some_and(|t| start.elapsed() >= t) {
            Some(StoppedBy::TimeLimit)
        } else {
            None
        };
        if let Some(stopped_by) = stopped_by {
            report.seconds = seconds;
            report.gpu_seconds = renderer.gpu_seconds();
            return Ok(TargetOutcome {
                report,
                target,
                reached,
                stopped_by,
            });
        }
    }
}
