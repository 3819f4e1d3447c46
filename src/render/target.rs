//! The stopping rule of `pathlab render --target-error 1%`: [`render_to_target`] renders in
//! chunks of doubling samples per pixel (4, 8, 16, …), reads the f64 sums after each chunk and
//! stops as soon as the image's estimated relative standard error
//! ([`crate::stats::PixelStats::relative_std_error`]) is at or below the target, or when the spp
//! or time limit is hit first. The estimate is the per-sample variance divided by n, which is the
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
    let t = s.trim();
    let value = match t.strip_suffix('%') {
        Some(p) => p.trim().parse::<f64>().map(|v| v / 100.0),
        None => t.parse::<f64>(),
    }
    .map_err(|_| {
        anyhow::anyhow!("--target-error `{s}`: expected a percentage (1%) or a fraction (0.01)")
    })?;
    if !(value > 0.0 && value < 1.0) {
        bail!("--target-error `{s}`: must be above 0 and below 100%");
    }
    Ok(value)
}

/// Which rule ended a [`render_to_target`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StoppedBy {
    Target,
    SppLimit,
    TimeLimit,
}

impl StoppedBy {
    pub fn describe(self) -> &'static str {
        match self {
            StoppedBy::Target => "the target error",
            StoppedBy::SppLimit => "the --spp limit",
            StoppedBy::TimeLimit => "the --time limit",
        }
    }
}

/// What a render to a target error did.
#[derive(Clone, Debug)]
pub struct TargetOutcome {
    pub report: RenderReport,
    pub target: f64,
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

/// Renders in doubling chunks until the relative standard error is at most `target` or `limit`
/// (spp, time; [`TARGET_DEFAULT_MAX_SPP`] when neither is set) ends it.
pub fn render_to_target(
    renderer: &mut Renderer,
    target: f64,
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
        let next = (2 * done).max(4).min(max_spp);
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
        let reached = renderer.sums()?.stats().relative_std_error();
        let stopped_by = if reached <= target {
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
