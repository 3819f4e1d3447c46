//! The `pathlab` command line: argument parsing and dispatch. Each command's options and body
//! live with its module (see `pathlab::cli`).

use clap::{Parser, Subcommand};
use pathlab::gpu::GpuContext;
use std::path::PathBuf;

#[derive(Parser)]
#[command(
    name = "pathlab",
    version,
    about = "A Monte Carlo renderer and estimator laboratory (WGSL kernels on Vulkan)"
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene (the built-in Cornell box when none is given).
    Render(pathlab::render::cli::RenderArgs),
    /// Describe a scene: triangles, materials, lights, cameras, bounds and its BVH.
    Info {
        /// A .gltf or .glb file; the built-in Cornell box when omitted.
        scene: Option<PathBuf>,
        /// The BSDF to describe the kernel with (as `render --bsdf`).
        #[arg(long, value_name = "BSDF")]
        bsdf: Option<pathlab::bsdf::BsdfKind>,
    },
    /// List the Vulkan adapters.
    Adapters,
    /// Measure samples/s, rays/s and the kernel's first-dispatch compile time.
    Bench(pathlab::render::bench::BenchArgs),
    /// Measure error against run time for several samplers, against a reference (CSV, JSON, plots).
    Converge(pathlab::converge::cli::ConvergeArgs),
    /// Tell two renders apart: per-pixel and image-level significance tests on pathlab EXRs
    /// with error layers (exit 0: no detectable difference, 1: different, 2: error), RMSE,
    /// relative MSE and the Khronos fidelity figure otherwise.
    Diff(pathlab::diff::cli::DiffArgs),
    /// Regenerate the lecture's estimator and sampler comparisons: images, strips and a table.
    Figures(pathlab::figures::cli::FiguresArgs),
    /// Open a window that shows the render converge (orbit, pan, zoom; keys switch sampler,
    /// integrator and strategy, save and reset).
    #[cfg(feature = "preview")]
    Preview(pathlab::preview::PreviewArgs),
    /// Combine render states (shards of `render --samples A..B`, checkpoints) into one image
    /// and state: refuses other renders' states and overlapping ranges, reports gaps.
    Merge(pathlab::render::merge::MergeArgs),
    /// Run the stress suite (numerical extremes) and print case, expected, measured, verdict.
    Stress(pathlab::stress::cli::StressArgs),
}

fn main() {
    let cli = Cli::parse();
    // Before any thread exists: these set environment variables the Vulkan driver reads.
    let cold = match &cli.command {
        Some(Command::Bench(b)) if b.cold_cache => {
            let dir =
                std::env::temp_dir().join(format!("pathlab-cold-cache-{}", std::process::id()));
            std::env::set_var("MESA_SHADER_CACHE_DIR", &dir);
            Some(dir)
        }
        _ => {
            pathlab::gpu::cache::configure_mesa_shader_cache();
            None
        }
    };
    #[cfg(feature = "preview")]
    let headless = !matches!(cli.command, Some(Command::Preview(_)));
    #[cfg(not(feature = "preview"))]
    let headless = true;
    if headless {
        pathlab::gpu::cache::quiet_headless_loader();
    }
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn")).init();
    // `diff` has its own exit statuses: 0 same, 1 different, 2 error.
    if let Some(Command::Diff(a)) = &cli.command {
        let code = match pathlab::diff::cli::run(a) {
            Ok(outcome) => outcome.exit_code(),
            Err(e) => {
                eprintln!("error: {e:#}");
                2
            }
        };
        std::process::exit(code);
    }
    let result = match cli.command {
        None => pathlab::render::cli::run(default_render_args()),
        Some(Command::Render(a)) => pathlab::render::cli::run(a),
        Some(Command::Info { scene, bsdf }) => pathlab::scene::info::run(scene.as_deref(), bsdf),
        Some(Command::Adapters) => adapters(),
        Some(Command::Bench(a)) => pathlab::render::bench::run(a),
        Some(Command::Converge(a)) => pathlab::converge::cli::run_cli(a),
        Some(Command::Diff(_)) => unreachable!("diff exits above"),
        Some(Command::Figures(a)) => pathlab::figures::cli::run_cli(a),
        #[cfg(feature = "preview")]
        Some(Command::Preview(a)) => pathlab::preview::window::run(a),
        Some(Command::Merge(a)) => pathlab::render::merge::run(&a),
        Some(Command::Stress(a)) => pathlab::stress::cli::run_cli(&a),
    };
    if let Some(dir) = cold {
        let _ = std::fs::remove_dir_all(dir);
    }
    if let Err(e) = result {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}

fn default_render_args() -> pathlab::render::cli::RenderArgs {
    match Cli::parse_from(["pathlab", "render"]).command {
        Some(Command::Render(a)) => a,
        _ => unreachable!("`render` parses to the render command"),
    }
}

fn adapters() -> anyhow::Result<()> {
    let list = pathlab::gpu::context::list_adapters();
    if list.is_empty() {
        // Creating a context gives the install hint.
        GpuContext::new(None)?;
    }
    for a in list {
        println!("{a}");
    }
    Ok(())
}
