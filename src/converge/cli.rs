//! `pathlab converge`: its options and what it does with them.

use crate::gpu::GpuContext;
use crate::render::PreparedScene;
use crate::sampler::SamplerKind;
use anyhow::Result;
use clap::Args;
use std::path::PathBuf;

#[derive(Args, Clone)]
pub struct ConvergeArgs {
    #[command(flatten)]
    pub scene: crate::cli::SceneArgs,
    /// A reference EXR of the same size; default: render one (see --reference-spp).
    #[arg(long)]
    pub reference: Option<PathBuf>,
    /// Samples per pixel of the reference rendered when no --reference is given.
    #[arg(long, default_value_t = 1024)]
    pub reference_spp: u64,
    /// Samplers to compare, comma-separated (the sampler registry).
    #[arg(
        long,
        value_enum,
        value_delimiter = ',',
        default_value = "independent,stratified,sobol"
    )]
    pub sampler: Vec<SamplerKind>,
    /// Estimators to compare, comma-separated: `path`, or `direct/STRATEGY` and
    /// `irradiance/STRATEGY` with a strategy of `pathlab render --help`'s list (biased strategies
    /// are refused). Every sampler runs with each.
    #[arg(long, value_delimiter = ',', default_value = "path")]
    pub estimator: Vec<String>,
    /// Wall-clock seconds for all configurations together (the reference not included).
    #[arg(long, default_value_t = 60.0)]
    pub budget: f64,
    #[arg(long, default_value_t = 64)]
    pub width: u32,
    #[arg(long, default_value_t = 64)]
    pub height: u32,
    #[arg(long, default_value_t = 8)]
    pub max_depth: u32,
    /// Independent replicas (seeds 1..=R) per configuration, for the bias/variance split.
    #[arg(long, default_value_t = 4)]
    pub replicas: u32,
    /// Adaptive sampling modes to compare, comma-separated: `none` (uniform), `pilot`,
    /// `threshold` (src/render/adaptive.rs); each runs with every (independent) sampler.
    #[arg(long, value_delimiter = ',', default_value = "none")]
    pub adaptive: Vec<String>,
    /// Output folder for converge.csv, converge.json, the plots and reference.exr.
    #[arg(short, long = "output", default_value = "converge")]
    pub output: PathBuf,
}

/// `pathlab converge`.
pub fn run_cli(args: ConvergeArgs) -> Result<()> {
    let estimators = args
        .estimator
        .iter()
        .map(|e| {
            e.parse::<crate::integrator::Estimator>()
                .map_err(|m| anyhow::anyhow!("--estimator {e}: {m}"))
        })
        .collect::<Result<Vec<_>>>()?;
    let adaptive =
        args.adaptive
            .iter()
            .map(|a| match a.trim() {
                "none" => Ok(None),
                other => <crate::render::adaptive::AdaptiveMode as clap::ValueEnum>::from_str(
                    other, true,
                )
                .map(Some)
                .map_err(|_| anyhow::anyhow!("--adaptive {a}: expected none, pilot or threshold")),
            })
            .collect::<Result<Vec<_>>>()?;
    let scene = args.scene.load()?;
    let camera = scene.camera(args.scene.camera)?;
    let ctx = GpuContext::new(args.scene.adapter.as_deref())?;
    let prepared = PreparedScene::new(&ctx, scene)?;
    let opts = super::ConvergeOptions {
        width: args.width,
        height: args.height,
        max_depth: args.max_depth,
        samplers: args.sampler,
        estimators,
        budget: args.budget,
        replicas: args.replicas,
        reference: match args.reference {
            Some(p) => super::ReferenceSource::File(p),
            None => super::ReferenceSource::Render {
                spp: args.reference_spp,
            },
        },
        out_dir: args.output.clone(),
        adaptive,
    };
    let result = super::run(&prepared, &camera, &opts, |l| println!("{l}"))?;
    println!("{}", result.reference_description);
    for f in &result.fits {
        let slope = |s: Option<f64>| s.map_or("-".to_string(), |s| format!("{s:.3}"));
        let at = |t: Option<f64>| match t {
            Some(t) if f.extrapolated => format!("{t:.1} s (extrapolated)"),
            Some(t) => format!("{t:.2} s"),
            None => "unknown".into(),
        };
        println!(
            "{:<12} {:<24} slope vs spp {}, vs seconds {}; 1% relative RMSE at {} wall, {} CPU",
            f.sampler,
            f.estimator,
            slope(f.slope_spp),
            slope(f.slope_seconds),
            at(f.seconds_to_1pct),
            at(f.cpu_seconds_to_1pct)
        );
    }
    println!("wrote {}", args.output.display());
    Ok(())
}
