//! `pathlab merge`: combines the render states of shards (`render --samples A..B`) or
//! checkpoints into one image and, optionally, one state.

use super::state::{self, NamedState, RenderState};
use crate::output::{self, ImageMeta};
use anyhow::{bail, Context, Result};
use clap::Args;
use std::path::PathBuf;

#[derive(Args, Clone)]
pub struct MergeArgs {
    /// Render states (from `render --checkpoint` or `--samples`), in any order.
    #[arg(required = true, value_name = "STATE")]
    pub states: Vec<PathBuf>,
    /// Outputs: .png, .exr (as `render` writes them) and/or .state (the merged state).
    #[arg(short, long = "output", required = true)]
    pub output: Vec<PathBuf>,
    /// Merge even when the states leave samples out (between their ranges or short of the
    /// declared total).
    #[arg(long)]
    pub allow_gaps: bool,
    /// Exposure in stops for the PNG.
    #[arg(long, default_value_t = 0.0)]
    pub exposure: f32,
    /// Tone mapping for the PNG (as `render --tonemap`).
    #[arg(long, value_enum, default_value_t = crate::output::Tonemap::Neutral)]
    pub tonemap: crate::output::Tonemap,
    /// No summary.
    #[arg(short, long)]
    pub quiet: bool,
}

fn is_state(p: &std::path::Path) -> bool {
    p.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("state"))
}

/// `pathlab merge`.
pub fn run(args: &MergeArgs) -> Result<()> {
    let (states_out, images): (Vec<PathBuf>, Vec<PathBuf>) =
        args.output.iter().cloned().partition(|p| is_state(p));
    for p in &images {
        output::OutputFormat::from_path(p)
            .with_context(|| format!("-o {} (or .state for the merged state)", p.display()))?;
        super::cli::check_writable(p)?;
    }
    for p in &states_out {
        state::check_writable(p, "-o")?;
    }
    if !args.exposure.is_finite() {
        bail!(
            "--exposure must be a finite number of stops, not {}",
            args.exposure
        );
    }
    let states = args
        .states
        .iter()
        .map(|p| {
            Ok(NamedState {
                name: p.display().to_string(),
                state: RenderState::read(p)?,
            })
        })
        .collect::<Result<Vec<_>>>()?;
    let count = states.len();
    let merged = state::merge(states, args.allow_gaps)?;
    let h = &merged.header;
    let stats = merged.sums.stats();
    let meta = ImageMeta {
        spp: merged.sums.n,
        seconds: 0.0,
        seed: h.identity.seed as u64,
        adapter: "merged".to_string(),
        scene: h.scene.clone(),
        extra: vec![
            ("max_depth".to_string(), h.identity.max_depth.to_string()),
            ("integrator".to_string(), h.identity.integrator.clone()),
            ("sampler".to_string(), h.identity.sampler.clone()),
            ("samples".to_string(), format!("{}..{}", h.begin, h.end)),
            ("merged_states".to_string(), count.to_string()),
        ],
    };
    output::write_outputs(&images, &stats, &meta, args.exposure, args.tonemap)
        .with_context(|| "writing the merged output failed")?;
    for p in &states_out {
        merged.write(p)?;
    }
    if !args.quiet {
        eprintln!(
            "merged {count} states of {}: samples {}..{} ({} per pixel), {}; {} non-finite \
             samples dropped",
            h.scene,
            h.begin,
            h.end,
            merged.sums.n,
            stats.error_summary().describe(),
            h.dropped_samples
        );
        for p in images.iter().chain(&states_out) {
            eprintln!("wrote {}", p.display());
        }
    }
    Ok(())
}
