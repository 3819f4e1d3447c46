//! The `pathlab` command line.

use anyhow::{bail, Context, Result};
use clap::{Args, Parser, Subcommand};
use pathlab::bvh::Bvh;
use pathlab::gpu::GpuContext;
use pathlab::output::{self, ImageMeta};
use pathlab::render::{RenderSettings, Renderer, Stop};
use pathlab::sampler::SamplerKind;
use pathlab::scene::{self, Scene};
use pathlab::timing::Stopwatch;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Duration;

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
    Render(RenderArgs),
    /// Describe a scene: triangles, materials, lights, cameras, bounds and its BVH.
    Info {
        /// A .gltf or .glb file; the built-in Cornell box when omitted.
        scene: Option<PathBuf>,
    },
    /// List the Vulkan adapters.
    Adapters,
    /// Measure samples/s, rays/s and the kernel's first-dispatch compile time.
    Bench(BenchArgs),
    /// Measure error against run time for several samplers, against a reference (CSV, JSON, plots).
    Converge(ConvergeArgs),
    /// Regenerate the lecture's estimator and sampler comparisons: images, strips and a table.
    Figures(FiguresArgs),
    /// Open a window that shows the render converging (orbit, pan, zoom; keys switch sampler,
    /// integrator and strategy, save and reset).
    #[cfg(feature = "preview")]
    Preview(pathlab::preview::PreviewArgs),
    /// Run the stress suite (numerical extremes) and print case, expected, measured, verdict.
    Stress {
        /// Smaller images and fewer samples.
        #[arg(long)]
        quick: bool,
        /// Run only this case (1–10).
        #[arg(long)]
        case: Option<u32>,
        /// Vulkan adapter to use, by part of its name (also PATHLAB_ADAPTER).
        #[arg(long)]
        adapter: Option<String>,
    },
}

#[derive(Args, Clone)]
struct FiguresArgs {
    /// Output folder (created if missing) for the PNGs, figures.csv and figures.md.
    out_dir: PathBuf,
    /// Width and height of every image (default 128; 32 with --quick).
    #[arg(long)]
    width: Option<u32>,
    /// Samples per pixel of each reference (default 1024; 256 with --quick).
    #[arg(long)]
    reference_spp: Option<u64>,
    /// Seed of every configuration; the references use seed + 0x5EED.
    #[arg(long, default_value_t = 1)]
    seed: u32,
    /// Tiny images and short references, for tests (explicit --width/--reference-spp win).
    #[arg(long)]
    quick: bool,
    /// Vulkan adapter to use, by part of its name (also PATHLAB_ADAPTER).
    #[arg(long)]
    adapter: Option<String>,
}

#[derive(Args, Clone)]
struct SceneArgs {
    /// A .gltf or .glb file; the built-in Cornell box when omitted.
    scene: Option<PathBuf>,
    /// Which of the file's cameras to use (0-based); default: the first, else one that frames the scene.
    #[arg(long)]
    camera: Option<usize>,
    /// Vulkan adapter to use, by part of its name (also PATHLAB_ADAPTER).
    #[arg(long)]
    adapter: Option<String>,
}

#[derive(Args, Clone)]
struct RenderArgs {
    #[command(flatten)]
    scene: SceneArgs,
    /// Samples per pixel (default 64 when no --time is given).
    #[arg(long)]
    spp: Option<u64>,
    /// Stop after this many seconds (with --spp: whichever comes first).
    #[arg(long)]
    time: Option<f64>,
    #[arg(long, default_value_t = 256)]
    width: u32,
    /// Default: the width divided by the camera's aspect ratio, else square.
    #[arg(long)]
    height: Option<u32>,
    /// Path segments: 1 = emitters seen directly, 2 = direct lighting, 8 = up to 7 bounces.
    #[arg(long, default_value_t = 8)]
    max_depth: u32,
    #[arg(long, default_value_t = 0)]
    seed: u32,
    /// Output files, .png (sRGB, tone mapped) and/or .exr (linear float, with variance layers).
    /// Default: <scene name>.png in the current folder.
    #[arg(short, long = "output")]
    output: Vec<PathBuf>,
    /// Exposure in stops for the PNG.
    #[arg(long, default_value_t = 0.0)]
    exposure: f32,
    /// Turn Russian roulette off.
    #[arg(long)]
    no_rr: bool,
    /// Depth (segments) from which Russian roulette may end paths.
    #[arg(long, default_value_t = 4)]
    rr_depth: u32,
    /// Samples per pixel per GPU pass (default: chosen from the image size).
    #[arg(long)]
    pass_spp: Option<u32>,
    /// Sample placement: independent, stratified, lhs, sobol, fixed, or grid (stratum centres
    /// shared by all pixels: deterministic, biased; direct/irradiance only; needs --spp).
    #[arg(long, default_value = "independent")]
    sampler: SamplerKind,
    /// Integrator: path (full path tracing), direct (direct lighting at the first hit) or
    /// irradiance (writes E(x) at the first hit).
    #[arg(long, default_value = "path")]
    integrator: pathlab::integrator::Integrator,
    /// Direct-lighting strategy for direct/irradiance: uniform, cosine, bsdf, light-area,
    /// light-solid-angle, mis-balance, mis-power; cv (control variate) for irradiance;
    /// light-rect (uniform on the scene's one rectangular light) and light-centre (BIASED: one
    /// shadow ray to that light's centre, as a point light).
    #[arg(long, default_value = "mis-power")]
    strategy: pathlab::integrator::Strategy,
    /// No progress bar or summary.
    #[arg(short, long)]
    quiet: bool,
    /// Stop when the estimated relative standard error falls below this (`1%` or `0.01`), or at
    /// the --spp / --time limit if that comes first. Independent sampler only.
    #[arg(long)]
    target_error: Option<String>,
    /// Render in tiles of at most this many pixels, one after another (path integrator, --spp
    /// only). Default: tiles only when the image is larger than one storage binding holds.
    #[arg(long)]
    tile_pixels: Option<u64>,
}

#[derive(Args, Clone)]
struct ConvergeArgs {
    #[command(flatten)]
    scene: SceneArgs,
    /// A reference EXR of the same size; default: render one (see --reference-spp).
    #[arg(long)]
    reference: Option<PathBuf>,
    /// Samples per pixel of the reference rendered when no --reference is given.
    #[arg(long, default_value_t = 1024)]
    reference_spp: u64,
    /// Samplers to compare, comma-separated.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "independent,stratified,sobol"
    )]
    sampler: Vec<SamplerKind>,
    /// Estimators to compare, comma-separated: `path`, or `direct/STRATEGY` and
    /// `irradiance/STRATEGY` (strategies: uniform, cosine, bsdf, light-area, light-solid-angle,
    /// mis-balance, mis-power, light-rect; `cv` for irradiance; the biased light-centre is
    /// refused). Every sampler runs with each.
    #[arg(long, value_delimiter = ',', default_value = "path")]
    estimator: Vec<String>,
    /// Wall-clock seconds for all configurations together (the reference not included).
    #[arg(long, default_value_t = 60.0)]
    budget: f64,
    #[arg(long, default_value_t = 64)]
    width: u32,
    #[arg(long, default_value_t = 64)]
    height: u32,
    #[arg(long, default_value_t = 8)]
    max_depth: u32,
    /// Independent replicas (seeds 1..=R) per configuration, for the bias/variance split.
    #[arg(long, default_value_t = 4)]
    replicas: u32,
    /// Output folder for converge.csv, converge.json, the plots and reference.exr.
    #[arg(short, long = "output", default_value = "converge")]
    output: PathBuf,
}

#[derive(Args, Clone)]
struct BenchArgs {
    #[command(flatten)]
    scene: SceneArgs,
    #[arg(long, default_value_t = 256)]
    width: u32,
    #[arg(long, default_value_t = 256)]
    height: u32,
    #[arg(long, default_value_t = 8)]
    max_depth: u32,
    /// Samples per pixel measured per kernel variant.
    #[arg(long, default_value_t = 64)]
    spp: u64,
    /// Use Russian roulette (the benchmark's yardstick runs without it).
    #[arg(long)]
    rr: bool,
    /// Measure the compile with an empty shader cache (a fresh temporary Mesa cache folder).
    #[arg(long)]
    cold_cache: bool,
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
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn")).init();
    let result = match cli.command {
        None => render(default_render_args()),
        Some(Command::Render(a)) => render(a),
        Some(Command::Info { scene }) => info(scene.as_deref()),
        Some(Command::Adapters) => adapters(),
        Some(Command::Bench(a)) => bench(a),
        Some(Command::Converge(a)) => converge(a),
        Some(Command::Figures(a)) => figures(a),
        #[cfg(feature = "preview")]
        Some(Command::Preview(a)) => pathlab::preview::window::run(a),
        Some(Command::Stress {
            quick,
            case,
            adapter,
        }) => stress(quick, case, adapter.as_deref()),
    };
    if let Some(dir) = cold {
        let _ = std::fs::remove_dir_all(dir);
    }
    if let Err(e) = result {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}

fn default_render_args() -> RenderArgs {
    match Cli::parse_from(["pathlab", "render"]).command {
        Some(Command::Render(a)) => a,
        _ => unreachable!("`render` parses to the render command"),
    }
}

fn load_scene(path: Option<&Path>) -> Result<Scene> {
    let scene = match path {
        Some(p) => scene::gltf::load(p)?,
        None => scene::builtin::cornell_box(),
    };
    Ok(scene)
}

fn info(path: Option<&Path>) -> Result<()> {
    let scene = load_scene(path)?;
    let b = scene.bounds();
    println!("scene:        {}", scene.name);
    println!("triangles:    {}", scene.triangle_count());
    println!("materials:    {}", scene.materials.len());
    println!("textures:     {}", scene.textures.len());
    println!(
        "area lights:  {} emissive triangles, total power {:.4}",
        scene.area_lights.len(),
        scene.total_light_power()
    );
    println!("punctual:     {} lights", scene.punctual_lights.len());
    println!("cameras:      {}", scene.cameras.len());
    println!(
        "bounds:       [{:.4}, {:.4}, {:.4}] .. [{:.4}, {:.4}, {:.4}]{}",
        b.min.x,
        b.min.y,
        b.min.z,
        b.max.x,
        b.max.y,
        b.max.z,
        if scene.origin == glam::DVec3::ZERO {
            String::new()
        } else {
            " (relative to the origin below)".into()
        }
    );
    if scene.origin != glam::DVec3::ZERO {
        let o = scene.origin;
        println!(
            "origin:       [{}, {}, {}] (the scene is rebased there for f32 precision)",
            o.x, o.y, o.z
        );
    }
    let bvh = Bvh::build(&scene.positions);
    let s = &bvh.stats;
    println!(
        "bvh:          {} nodes, {} leaves ({}..{} triangles, mean {:.2}), depth {}, SAH cost {:.3}, {:.1} bytes/triangle, built in {:.3} s",
        s.nodes, s.leaves, s.min_leaf_size, s.max_leaf_size, s.avg_leaf_size, s.depth, s.sah_cost,
        s.bytes_per_triangle, s.build_seconds
    );
    let features = pathlab::scene::SceneFeatures::of(&scene);
    let names = features.names();
    println!(
        "features:     {}",
        if names.is_empty() {
            "none".to_string()
        } else {
            names.join(", ")
        }
    );
    let kernel = pathlab::render::kernel::KernelFeatures::of_scene(&scene);
    println!(
        "kernel:       {} ({} bytes of WGSL)",
        kernel.name(),
        pathlab::render::kernel::path_kernel_source(&kernel).len()
    );
    for u in features.unsupported() {
        println!("note:         {u}");
    }
    for w in &scene.warnings {
        println!("warning:      {w}");
    }
    Ok(())
}

fn adapters() -> Result<()> {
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

fn output_paths(args: &RenderArgs) -> Result<Vec<PathBuf>> {
    let paths = if args.output.is_empty() {
        let stem = args
            .scene
            .scene
            .as_ref()
            .and_then(|p| p.file_stem())
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "cornell-box".to_string());
        vec![PathBuf::from(format!("{stem}.png"))]
    } else {
        args.output.clone()
    };
    for p in &paths {
        output::OutputFormat::from_path(p)?;
    }
    Ok(paths)
}

fn render(args: RenderArgs) -> Result<()> {
    if let Some(t) = args.time {
        if !(t > 0.0 && t.is_finite()) {
            bail!("--time must be a positive number of seconds, not {t}");
        }
    }
    if args.spp == Some(0) {
        bail!("--spp must be at least 1");
    }
    if args.sampler.needs_total() && args.spp.is_none() && args.time.is_some() {
        bail!(
            "--sampler {} places a planned number of samples: give --spp (with or without --time)",
            args.sampler.name()
        );
    }
    let target = match &args.target_error {
        Some(t) => {
            let t = pathlab::converge::parse_target_error(t)?;
            pathlab::converge::check_target_sampler(args.sampler)?;
            Some(t)
        }
        None => None,
    };
    let paths = output_paths(&args)?;
    let estimator = pathlab::integrator::Estimator::new(args.integrator, args.strategy)
        .map_err(anyhow::Error::msg)?;
    let scene = load_scene(args.scene.scene.as_deref())?;
    for u in pathlab::scene::SceneFeatures::of(&scene).unsupported() {
        log::warn!("{}: {u}", scene.name);
    }
    let camera = scene.camera(args.scene.camera)?;
    let height = args.height.unwrap_or_else(|| {
        let aspect = camera.aspect_ratio.unwrap_or(1.0);
        ((args.width as f32 / aspect).round() as u32).max(1)
    });
    let ctx = GpuContext::new(args.scene.adapter.as_deref())?;
    let bvh = Bvh::build(&scene.positions);
    let settings = RenderSettings {
        width: args.width,
        height,
        max_depth: args.max_depth,
        seed: args.seed,
        rr_depth: (!args.no_rr).then_some(args.rr_depth),
        pass_spp: args.pass_spp,
        count_rays: false,
        general_kernel: false,
        sampler: args.sampler,
    };
    // Images larger than one storage binding holds render in tiles.
    if args.tile_pixels == Some(0) {
        bail!("--tile-pixels must be at least 1");
    }
    if args.tile_pixels.is_some()
        || height <= pathlab::render::MAX_HEIGHT
            && args.width <= pathlab::render::MAX_WIDTH
            && pathlab::render::check_size(&ctx, args.width, height).is_err()
    {
        return render_in_tiles(
            &args, &ctx, &scene, &bvh, &camera, &settings, estimator, &paths,
        );
    }
    let mut renderer = Renderer::with_estimator(&ctx, &scene, &bvh, &camera, &settings, estimator)?;
    let stop = Stop {
        spp: args.spp.or(if args.time.is_none() && target.is_none() {
            Some(64)
        } else {
            None
        }),
        time: args.time.map(Duration::from_secs_f64),
    };
    let show = !args.quiet && std::io::stderr().is_terminal();
    let bar = if show {
        let bar = match stop.spp {
            Some(n) => indicatif::ProgressBar::new(n),
            None => indicatif::ProgressBar::new_spinner(),
        };
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:40} {pos}/{len} spp  {elapsed_precise}  {msg}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        Some(bar)
    } else {
        None
    };
    let pixels = settings.width as f64 * settings.height as f64;
    let clock = Stopwatch::start();
    let progress = |done| {
        if let Some(bar) = &bar {
            bar.set_position(done);
            let rate = done as f64 * pixels / clock.wall().max(1e-9);
            bar.set_message(format!("{:.2} M samples/s", rate / 1e6));
        }
    };
    let (report, outcome) = match target {
        Some(t) => {
            let o = pathlab::converge::render_to_target(
                &mut renderer,
                args.sampler,
                t,
                stop,
                progress,
            )?;
            (o.report.clone(), Some(o))
        }
        None => (renderer.render(stop, progress)?, None),
    };
    if let Some(bar) = bar {
        bar.finish_and_clear();
    }
    let sums = renderer.sums()?;
    let stats = sums.stats();
    write_render(
        &args,
        &ctx,
        &scene,
        estimator,
        &report,
        &stats,
        &paths,
        vec![],
    )?;
    if !args.quiet {
        eprintln!(
            "{}: {} spp at {}×{} in {:.2} s ({:.2} M samples/s) on {}; relative standard error {:.3}%; \
             {} non-finite samples dropped",
            scene.name,
            report.spp,
            settings.width,
            settings.height,
            report.seconds,
            report.spp as f64 * pixels / report.seconds.max(1e-9) / 1e6,
            ctx.info.name,
            100.0 * stats.relative_std_error(),
            report.dropped_samples
        );
        if let Some(g) = report.gpu_seconds {
            eprintln!(
                "GPU time {g:.2} s by timestamp queries ({:.2} M samples per GPU second)",
                report.spp as f64 * pixels / g.max(1e-9) / 1e6
            );
        }
        if let Some(o) = &outcome {
            eprintln!(
                "target error {:.3}%, reached {:.3}%: stopped by {}",
                100.0 * o.target,
                100.0 * o.reached,
                o.stopped_by.describe()
            );
        }
        for p in &paths {
            eprintln!("wrote {}", p.display());
        }
    }
    Ok(())
}

/// Writes a render's outputs with its metadata (plus `extra` attributes) and warns about
/// dropped samples: what `render` does after sampling, tiled or not.
#[allow(clippy::too_many_arguments)]
fn write_render(
    args: &RenderArgs,
    ctx: &GpuContext,
    scene: &Scene,
    estimator: pathlab::integrator::Estimator,
    report: &pathlab::render::RenderReport,
    stats: &pathlab::stats::PixelStats,
    paths: &[PathBuf],
    extra: Vec<(String, String)>,
) -> Result<()> {
    let meta = ImageMeta {
        spp: report.spp,
        seconds: report.seconds,
        seed: args.seed as u64,
        adapter: ctx.info.name.clone(),
        scene: scene.name.clone(),
        extra: [
            ("max_depth".to_string(), args.max_depth.to_string()),
            ("integrator".to_string(), estimator.name()),
            ("sampler".to_string(), args.sampler.name().to_string()),
        ]
        .into_iter()
        .chain(extra)
        .chain(
            report
                .gpu_seconds
                .map(|g| ("gpu_seconds".to_string(), format!("{g:.6}"))),
        )
        .collect(),
    };
    output::write_outputs(paths, stats, &meta, args.exposure)
        .with_context(|| "writing the output failed")?;
    if report.dropped_samples > 0 {
        log::warn!(
            "{} samples were not finite and were dropped",
            report.dropped_samples
        );
    }
    Ok(())
}

/// `render` of an image larger than one storage binding holds: tile after tile
/// ([`Renderer::render_tiled`]), each tile's statistics copied into the full image, then written
/// as `render` writes. The path integrator and a sample count only (a tile is rendered to its
/// end before the next starts, so `--time` and `--target-error` have no meaning here).
#[allow(clippy::too_many_arguments)]
fn render_in_tiles(
    args: &RenderArgs,
    ctx: &GpuContext,
    scene: &Scene,
    bvh: &Bvh,
    camera: &pathlab::scene::Camera,
    settings: &RenderSettings,
    estimator: pathlab::integrator::Estimator,
    paths: &[PathBuf],
) -> Result<()> {
    let (w, h) = (settings.width, settings.height);
    if estimator != pathlab::integrator::Estimator::default() {
        bail!(
            "image size {w}×{h} renders in tiles (it is larger than one storage binding of {} \
             holds, or --tile-pixels was given), which support the path integrator only (not {})",
            ctx.info.name,
            estimator.name()
        );
    }
    if args.time.is_some() || args.target_error.is_some() {
        bail!(
            "image size {w}×{h} renders in tiles, one after another: give --spp only (not --time \
             or --target-error)"
        );
    }
    let spp = args.spp.unwrap_or(64);
    let pixels = w as usize * h as usize;
    let mut full = pathlab::stats::PixelStats {
        width: w,
        height: h,
        n: spp,
        mean: vec![[0.0; 3]; pixels],
        variance: vec![[0.0; 3]; pixels],
        std_error: vec![[0.0; 3]; pixels],
        luminance_mean: vec![0.0; pixels],
        luminance_variance: vec![0.0; pixels],
    };
    let mut tiles = 0u32;
    let report = Renderer::render_tiled(
        ctx,
        scene,
        bvh,
        camera,
        settings,
        spp,
        args.tile_pixels,
        |tile, sums| {
            let t = sums.stats();
            for row in 0..tile.height as usize {
                let src = row * tile.width as usize;
                let dst = (tile.y as usize + row) * w as usize + tile.x as usize;
                let n = tile.width as usize;
                full.mean[dst..dst + n].copy_from_slice(&t.mean[src..src + n]);
                full.variance[dst..dst + n].copy_from_slice(&t.variance[src..src + n]);
                full.std_error[dst..dst + n].copy_from_slice(&t.std_error[src..src + n]);
                full.luminance_mean[dst..dst + n].copy_from_slice(&t.luminance_mean[src..src + n]);
                full.luminance_variance[dst..dst + n]
                    .copy_from_slice(&t.luminance_variance[src..src + n]);
            }
            tiles += 1;
            Ok(())
        },
    )?;
    let extra = vec![("tile_count".to_string(), tiles.to_string())];
    write_render(args, ctx, scene, estimator, &report, &full, paths, extra)?;
    if !args.quiet {
        eprintln!(
            "{}: {spp} spp at {w}×{h} in {tiles} tiles, {:.2} s ({:.2} M samples/s) on {}; \
             relative standard error {:.3}%; {} non-finite samples dropped",
            scene.name,
            report.seconds,
            spp as f64 * pixels as f64 / report.seconds.max(1e-9) / 1e6,
            ctx.info.name,
            100.0 * full.relative_std_error(),
            report.dropped_samples
        );
        if let Some(g) = report.gpu_seconds {
            eprintln!("GPU time {g:.2} s by timestamp queries");
        }
        for p in paths {
            eprintln!("wrote {}", p.display());
        }
    }
    Ok(())
}

fn converge(args: ConvergeArgs) -> Result<()> {
    let estimators = args
        .estimator
        .iter()
        .map(|e| {
            e.parse::<pathlab::integrator::Estimator>()
                .map_err(|m| anyhow::anyhow!("--estimator {e}: {m}"))
        })
        .collect::<Result<Vec<_>>>()?;
    let scene = load_scene(args.scene.scene.as_deref())?;
    let camera = scene.camera(args.scene.camera)?;
    let ctx = GpuContext::new(args.scene.adapter.as_deref())?;
    let bvh = Bvh::build(&scene.positions);
    let opts = pathlab::converge::ConvergeOptions {
        width: args.width,
        height: args.height,
        max_depth: args.max_depth,
        samplers: args.sampler,
        estimators,
        budget: args.budget,
        replicas: args.replicas,
        reference: match args.reference {
            Some(p) => pathlab::converge::ReferenceSource::File(p),
            None => pathlab::converge::ReferenceSource::Render {
                spp: args.reference_spp,
            },
        },
        out_dir: args.output.clone(),
    };
    let result = pathlab::converge::run(&ctx, &scene, &bvh, &camera, &opts, |l| println!("{l}"))?;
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

fn figures(args: FiguresArgs) -> Result<()> {
    let base = if args.quick {
        pathlab::figures::FiguresOptions::quick(args.out_dir.clone())
    } else {
        pathlab::figures::FiguresOptions::new(args.out_dir.clone())
    };
    let opts = pathlab::figures::FiguresOptions {
        size: args.width.unwrap_or(base.size),
        reference_spp: args.reference_spp.unwrap_or(base.reference_spp),
        seed: args.seed,
        ..base
    };
    pathlab::figures::check_options(&opts)?;
    let ctx = GpuContext::new(args.adapter.as_deref())?;
    let clock = Stopwatch::start();
    let result = pathlab::figures::run(&ctx, &opts, |l| println!("{l}"))?;
    println!(
        "wrote {} files to {} in {:.1} s",
        result.files.len(),
        opts.out_dir.display(),
        clock.wall()
    );
    Ok(())
}

fn bench(args: BenchArgs) -> Result<()> {
    let scene = load_scene(args.scene.scene.as_deref())?;
    let camera = scene.camera(args.scene.camera)?;
    let ctx = GpuContext::new(args.scene.adapter.as_deref())?;
    let bvh = Bvh::build(&scene.positions);
    println!(
        "bench: {} at {}×{}, max depth {}, {} spp per variant, Russian roulette {}, on {}",
        scene.name,
        args.width,
        args.height,
        args.max_depth,
        args.spp,
        if args.rr { "on" } else { "off" },
        ctx.info
    );
    println!(
        "{:<28} {:>9} {:>11} {:>9} {:>13} {:>13} {:>10}",
        "kernel", "WGSL B", "compile s", "wall s", "M samples/s", "M rays/s", "rays/spl"
    );
    if args.cold_cache {
        println!("(shader cache empty at start: compile times are cold)");
    }
    let variants: &[bool] = &[false, true];
    for &general in variants {
        let settings = RenderSettings {
            width: args.width,
            height: args.height,
            max_depth: args.max_depth,
            seed: 1,
            rr_depth: args.rr.then_some(4),
            pass_spp: None,
            count_rays: true,
            general_kernel: general,
            sampler: Default::default(),
        };
        let mut r = Renderer::new(&ctx, &scene, &bvh, &camera, &settings)?;
        let clock = Stopwatch::start();
        let report = r.render_spp(args.spp)?;
        let wall = clock.wall();
        let samples = report.spp as f64 * args.width as f64 * args.height as f64;
        let label = format!(
            "{}{}",
            r.features.name(),
            if general { " (general)" } else { "" }
        );
        println!(
            "{:<28} {:>9} {:>11.3} {:>9.3} {:>13.3} {:>13.3} {:>10.2}",
            label,
            r.kernel_bytes,
            report.compile_seconds,
            wall,
            samples / wall / 1e6,
            report.rays as f64 / wall / 1e6,
            report.rays as f64 / samples
        );
        if let Some(cpu) = clock.cpu() {
            println!(
                "{:<28} process CPU {:.3} s: {:.3} M samples per CPU-second",
                "",
                cpu,
                samples / cpu.max(1e-9) / 1e6
            );
        }
        if let Some(gpu) = report.gpu_seconds {
            println!(
                "{:<28} GPU {:.3} s (timestamp queries): {:.3} M samples per GPU-second",
                "",
                gpu,
                samples / gpu.max(1e-9) / 1e6
            );
        }
    }
    Ok(())
}

/// `pathlab stress`: runs the cases of `pathlab::stress`, prints the table, fails if any check does.
fn stress(quick: bool, case: Option<u32>, adapter: Option<&str>) -> Result<()> {
    let ctx = GpuContext::new(adapter)?;
    let env = pathlab::stress::Env { ctx: &ctx, quick };
    let ids: Vec<u32> = match case {
        Some(c) => vec![c],
        None => pathlab::stress::CASES.iter().map(|c| c.id).collect(),
    };
    let mut rows = Vec::new();
    for id in ids {
        let t = std::time::Instant::now();
        let title = pathlab::stress::CASES
            .iter()
            .find(|c| c.id == id)
            .map_or("?", |c| c.title);
        match pathlab::stress::run_case(&env, id) {
            Ok(r) => rows.extend(r),
            Err(e) => rows.push(pathlab::stress::Row {
                case: id,
                check: title.to_string(),
                expected: "runs".into(),
                measured: format!("error: {e:#}"),
                pass: false,
            }),
        }
        eprintln!("case {id} ({title}): {:.1} s", t.elapsed().as_secs_f64());
    }
    println!("{}", pathlab::stress::table(&rows));
    let failed = rows.iter().filter(|r| !r.pass).count();
    println!("{} checks, {failed} failed ({})", rows.len(), ctx.info.name);
    if failed > 0 {
        anyhow::bail!("{failed} stress checks failed");
    }
    Ok(())
}
