//! `pathlab figures`: its options and what it does with them.

use crate::gpu::GpuContext;
use crate::timing::Stopwatch;
use anyhow::Result;
use clap::Args;
use std::path::PathBuf;

#[derive(Args, Clone)]
pub struct FiguresArgs {
    /// Output folder (created if missing) for the PNGs, figures.csv and figures.md.
    pub out_dir: PathBuf,
    /// Width and height of every image (default 128; 32 with --quick).
    #[arg(long)]
    pub width: Option<u32>,
    /// Samples per pixel of each reference (default 1024; 256 with --quick).
    #[arg(long)]
    pub reference_spp: Option<u64>,
    /// Seed of every configuration; the references use seed + 0x5EED.
    #[arg(long, default_value_t = 1)]
    pub seed: u32,
    /// Tiny images and short references, for tests (explicit --width/--reference-spp win).
    #[arg(long)]
    pub quick: bool,
    /// Vulkan adapter to use, by part of its name (also PATHLAB_ADAPTER).
    #[arg(long)]
    pub adapter: Option<String>,
}

/// `pathlab figures`.
pub fn run_cli(args: FiguresArgs) -> Result<()> {
    let base = if args.quick {
        super::FiguresOptions::quick(args.out_dir.clone())
    } else {
        super::FiguresOptions::new(args.out_dir.clone())
    };
    let opts = super::FiguresOptions {
        size: args.width.unwrap_or(base.size),
        reference_spp: args.reference_spp.unwrap_or(base.reference_spp),
        seed: args.seed,
        ..base
    };
    super::check_options(&opts)?;
    let ctx = GpuContext::new(args.adapter.as_deref())?;
    let clock = Stopwatch::start();
    let result = super::run(&ctx, &opts, |l| println!("{l}"))?;
    println!(
        "wrote {} files to {} in {:.1} s",
        result.files.len(),
        opts.out_dir.display(),
        clock.wall()
    );
    Ok(())
}
