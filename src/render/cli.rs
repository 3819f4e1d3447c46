//! `pathlab render`: its options and what it does with them.

use super::{PreparedScene, RenderSettings, Renderer, Stop};
use crate::gpu::GpuContext;
use crate::integrator::Estimator;
use crate::output::{self, ImageMeta};
use crate::scene::Camera;
use crate::timing::Stopwatch;
use anyhow::{bail, Context, Result};
use clap::Args;
use std::io::IsTerminal;
use std::path::PathBuf;
use std::time::Duration;

#[derive(Args, Clone)]
pub struct RenderArgs {
    #[command(flatten)]
    pub scene: crate::cli::SceneArgs,
    /// Samples per pixel (default 64 when no --time is given).
    #[arg(long)]
    pub spp: Option<u64>,
    /// Stop after this many seconds (with --spp: whichever comes first).
    #[arg(long)]
    pub time: Option<f64>,
    #[command(flatten)]
    pub size: crate::cli::SizeArgs,
    #[command(flatten)]
    pub path: crate::cli::PathArgs,
    /// Output files, .png (sRGB, tone mapped) and/or .exr (linear float, with variance layers).
    /// Default: <scene name>.png in the current folder (none for a --samples shard).
    #[arg(short, long = "output")]
    pub output: Vec<PathBuf>,
    /// Exposure in stops for the PNG.
    #[arg(long, default_value_t = 0.0)]
    pub exposure: f32,
    /// Tone mapping for the PNG (EXR stays linear): neutral (Khronos PBR Neutral: base colours
    /// as authored), agx, aces, or clamp (no curve: values in [0, 1] exactly linear).
    #[arg(long, value_enum, default_value_t = crate::output::Tonemap::Neutral)]
    pub tonemap: crate::output::Tonemap,
    /// Samples per pixel per GPU pass (default: chosen from the image size).
    #[arg(long)]
    pub pass_spp: Option<u32>,
    #[command(flatten)]
    pub technique: crate::cli::TechniqueArgs,
    /// No progress bar or summary.
    #[arg(short, long)]
    pub quiet: bool,
    /// Stop when the estimated image error falls below this, or at the --spp / --time limit if
    /// that comes first: `[rms|median|pNN:]VALUE`, VALUE `1%` or `0.01`; `p95:1%` = 95% of the
    /// pixels have a relative error (standard error over value) of at most 1%, `rms:1%` = the
    /// RMS of the standard errors is 1% of the mean. A bare `1%` means `p95:1%`. Independent
    /// sampler only.
    #[arg(long)]
    pub target_error: Option<String>,
    /// Adaptive sampling: `pilot` (the default; unbiased: a pilot stage decides each pixel's
    /// count from its neighbours' samples, never its own) or `threshold` (biased, Cycles' noise threshold: a pixel
    /// stops when its filtered error is below --target-error, or a threshold that halves).
    /// --spp is then the mean budget per pixel. Path integrator, independent sampler.
    #[arg(long, value_enum, num_args = 0..=1, default_missing_value = "pilot")]
    pub adaptive: Option<super::adaptive::AdaptiveMode>,
    /// Render in tiles of at most this many pixels, one after another (path integrator, --spp
    /// only). Default: tiles only when the image is larger than one storage binding holds.
    #[arg(long)]
    pub tile_pixels: Option<u64>,
    /// Write the render state (sums, sums of squares, counts; see `render::state`) to this file,
    /// atomically, every --checkpoint-every seconds and at the end; SIGINT/SIGTERM then stop
    /// after the pass in flight, write the state and the outputs, and say how to resume.
    #[arg(long, value_name = "FILE")]
    pub checkpoint: Option<PathBuf>,
    /// Seconds between two checkpoints (0: after every pass).
    #[arg(long, value_name = "SECONDS", default_value_t = super::state::DEFAULT_CHECKPOINT_SECONDS)]
    pub checkpoint_every: f64,
    /// A checkpoint that cannot be written (a full disk) is a warning and the render goes on;
    /// without this it ends the render with the error.
    #[arg(long)]
    pub checkpoint_keep_going: bool,
    /// Continue the render whose state this file holds (written by --checkpoint) to the
    /// --spp / --time / --target-error goal; checkpoints go on to the same file unless
    /// --checkpoint names another.
    #[arg(long, value_name = "FILE")]
    pub resume: Option<PathBuf>,
    /// Render only samples A..B−1 of every pixel of a render of --spp TOTAL samples (a shard:
    /// the samplers place them as part of the whole set), and write its state to --checkpoint;
    /// `pathlab merge` combines the shards.
    #[arg(long, value_name = "A..B")]
    pub samples: Option<String>,
}

/// Parses `A..B` (`--samples`): A < B.
pub fn parse_samples(s: &str) -> Result<std::ops::Range<u64>> {
    let parsed = s
        .split_once("..")
        .and_then(|(a, b)| Some((a.trim().parse::<u64>().ok()?, b.trim().parse::<u64>().ok()?)));
    match parsed {
        Some((a, b)) if a < b => Ok(a..b),
        Some((a, b)) => bail!("--samples {a}..{b}: the range is empty (A must be less than B)"),
        None => bail!("--samples {s}: expected A..B, sample indices A < B, e.g. 0..64"),
    }
}

/// What `--checkpoint`, `--resume` and `--samples` ask of a render, checked before any work.
struct Persistence {
    /// Where states are written.
    checkpoint: Option<PathBuf>,
    every: Duration,
    /// The state to continue, read and checked.
    resume: Option<(PathBuf, super::state::RenderState)>,
    samples: Option<std::ops::Range<u64>>,
}

impl Persistence {
    fn of(args: &RenderArgs) -> Result<Option<Persistence>> {
        if args.checkpoint.is_none() && args.resume.is_none() && args.samples.is_none() {
            return Ok(None);
        }
        if !(args.checkpoint_every >= 0.0 && args.checkpoint_every.is_finite()) {
            bail!(
                "--checkpoint-every must be a number of seconds (0 or more), not {}",
                args.checkpoint_every
            );
        }
        if args.tile_pixels.is_some() {
            bail!("--checkpoint, --resume and --samples do not work with --tile-pixels");
        }
        let samples = args.samples.as_deref().map(parse_samples).transpose()?;
        if let Some(r) = &samples {
            let Some(total) = args.spp else {
                bail!(
                    "--samples {}..{} renders part of a render: give that render's total with                      --spp TOTAL",
                    r.start,
                    r.end
                );
            };
            if r.end > total {
                bail!("--samples {}..{} goes past --spp {total}", r.start, r.end);
            }
            if args.time.is_some() || args.target_error.is_some() {
                bail!("--samples renders a fixed range: not with --time or --target-error");
            }
        }
        let checkpoint = args.checkpoint.clone().or_else(|| args.resume.clone());
        let Some(path) = &checkpoint else {
            bail!("--samples writes its shard's state: give --checkpoint FILE");
        };
        super::state::check_writable(path, "--checkpoint")?;
        let resume = match &args.resume {
            Some(p) => Some((p.clone(), super::state::RenderState::read(p)?)),
            None => None,
        };
        Ok(Some(Persistence {
            checkpoint,
            every: Duration::from_secs_f64(args.checkpoint_every),
            resume,
            samples,
        }))
    }

    /// Sets `renderer` up: the resumed state (checked against this render's `identity`) or the
    /// shard's first sample, the planned total, the checkpoints and the signal handlers.
    fn apply(
        self,
        renderer: &mut Renderer,
        identity: super::state::Identity,
        args: &RenderArgs,
    ) -> Result<Option<std::sync::Arc<std::sync::atomic::AtomicBool>>> {
        let first = self.samples.as_ref().map_or(0, |r| r.start);
        if self.samples.is_some() {
            renderer.set_declared_total(args.spp);
        }
        if self.resume.is_none() {
            renderer.start_at(first)?;
        }
        if let Some((path, state)) = self.resume {
            let name = path.display().to_string();
            identity.check_same("this render", &state.header.identity, &name)?;
            let h = &state.header;
            let held = state.sums.n + h.partial.as_ref().map_or(0, |p| p.unfolded);
            if h.begin != first || held != h.end - h.begin {
                bail!(
                    "{name} holds samples {}..{}{}; this render starts at sample {first}{}",
                    h.begin,
                    h.end,
                    if held != h.end - h.begin {
                        " with gaps"
                    } else {
                        ""
                    },
                    if first > 0 { " (--samples)" } else { "" }
                );
            }
            if let Some(goal) = self.samples.as_ref().map(|r| r.end).or(args.spp) {
                if h.end > goal {
                    bail!(
                        "{name} already holds samples {}..{}, past this render's goal of {goal}",
                        h.begin,
                        h.end
                    );
                }
            }
            renderer.resume_from(state)?;
        }
        let scene = renderer.prepared.scene.name.clone();
        let flag = match self.checkpoint {
            Some(path) => {
                let mut c = super::state::Checkpointer::new(path, self.every, identity, scene);
                c.keep_going = args.checkpoint_keep_going;
                renderer.set_checkpoint(Some(c));
                let flag = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
                for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
                    // A second signal ends the process at once.
                    signal_hook::flag::register_conditional_shutdown(signal, 1, flag.clone())?;
                    signal_hook::flag::register(signal, flag.clone())?;
                }
                renderer.set_interrupt(flag.clone());
                Some(flag)
            }
            None => None,
        };
        Ok(flag)
    }
}

pub fn output_paths(args: &RenderArgs) -> Result<Vec<PathBuf>> {
    // A shard's output is its state (--checkpoint); images only when asked for.
    let paths = if args.output.is_empty() && args.samples.is_some() {
        vec![]
    } else if args.output.is_empty() {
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
        output::OutputFormat::from_path(p).with_context(|| format!("-o {}", p.display()))?;
        check_writable(p)?;
    }
    Ok(paths)
}

/// Refuses an output path whose folder is missing, is not a folder, or cannot be written, before
/// anything is rendered (a long render must not be lost at the end).
pub fn check_writable(path: &std::path::Path) -> Result<()> {
    super::state::check_writable(path, "-o")
}

/// `pathlab render`.
pub fn run(args: RenderArgs) -> Result<()> {
    if let Some(t) = args.time {
        if !(t > 0.0 && t.is_finite()) {
            bail!("--time must be a positive number of seconds, not {t}");
        }
    }
    if args.spp == Some(0) {
        bail!("--spp must be at least 1");
    }
    // The kernels index a pixel's samples with a u32: beyond 2^32 the sequence would repeat.
    if let Some(n) = args.spp.filter(|&n| n > super::MAX_SPP) {
        bail!(
            "--spp {n}: at most {} samples per pixel (2^32; the sample index is 32 bits)",
            super::MAX_SPP
        );
    }
    if args.pass_spp == Some(0) {
        bail!("--pass-spp must be at least 1 (leave it out to size passes from the image)");
    }
    if !args.exposure.is_finite() {
        bail!(
            "--exposure must be a finite number of stops, not {}",
            args.exposure
        );
    }
    args.path.check()?;
    if args.technique.sampler.needs_total() && args.spp.is_none() && args.time.is_some() {
        bail!(
            "--sampler {} places a planned number of samples: give --spp (with or without --time)",
            args.technique.sampler.name()
        );
    }
    let target = match &args.target_error {
        Some(t) => {
            let t = super::target::parse_target(t)?;
            super::target::check_target_sampler(args.technique.sampler)?;
            Some(t)
        }
        None => None,
    };
    let paths = output_paths(&args)?;
    // A state to resume is read and checked, and the checkpoint's folder probed, before the
    // scene is loaded or anything rendered.
    let persistence = Persistence::of(&args)?;
    let estimator = args.technique.estimator()?;
    let scene = args.scene.load()?;
    for u in crate::scene::SceneFeatures::of(&scene).unsupported() {
        log::warn!("{}: {u}", scene.name);
    }
    let camera = scene.camera(args.scene.camera)?;
    let (width, height) = args.size.resolve(&camera);
    let ctx = GpuContext::new(args.scene.adapter.as_deref())?;
    let settings = RenderSettings {
        width,
        height,
        max_depth: args.path.max_depth,
        seed: args.path.seed,
        rr_depth: args.path.roulette(),
        pass_spp: args.pass_spp,
        count_rays: false,
        general_kernel: false,
        pacing: Default::default(),
        sampler: args.technique.sampler,
    };
    // Images larger than one storage binding holds render in tiles.
    if args.tile_pixels == Some(0) {
        bail!("--tile-pixels must be at least 1");
    }
    let tiled = args.tile_pixels.is_some()
        || persistence.is_none()
            && height <= crate::render::MAX_HEIGHT
            && width <= crate::render::MAX_WIDTH
            && crate::render::check_size(&ctx, width, height).is_err();
    // Before the BVH is built or anything rendered.
    crate::render::check_host_memory(width, height, tiled)?;
    if tiled && args.adaptive.is_some() {
        bail!(
            "image size {width}×{height} renders in tiles (larger than one storage binding, or \
             --tile-pixels), which --adaptive does not support"
        );
    }
    if tiled {
        let prepared = PreparedScene::new(&ctx, scene)?;
        return render_in_tiles(&args, &prepared, &camera, &settings, estimator, &paths);
    }
    if let Some(mode) = args.adaptive {
        if args.checkpoint.is_some() || args.resume.is_some() || args.samples.is_some() {
            bail!(
                "--adaptive renders in one go: --checkpoint, --resume and --samples are for \
                 uniform renders (a resumed or sharded adaptive render would have to share its \
                 pilot and its allocation)"
            );
        }
        if estimator != Estimator::default() {
            bail!(
                "--adaptive renders with the path integrator only (not {})",
                estimator.name()
            );
        }
        let prepared = PreparedScene::new(&ctx, scene)?;
        return render_adaptive(&args, &prepared, &camera, &settings, mode, target, &paths);
    }
    let prepared = PreparedScene::new(&ctx, scene)?;
    let scene = &prepared.scene;
    let mut renderer = Renderer::with_estimator(&prepared, &camera, &settings, estimator)?;
    let shard = persistence.as_ref().and_then(|p| p.samples.clone());
    let interrupt = match persistence {
        Some(p) => {
            let identity = super::state::Identity::of(
                &prepared,
                &camera,
                &settings,
                estimator,
                &renderer.features,
                args.spp,
            );
            p.apply(&mut renderer, identity, &args)?
        }
        None => None,
    };
    let stop = Stop {
        spp: shard.as_ref().map(|r| r.end).or(args.spp).or(
            if args.time.is_none() && target.is_none() {
                Some(64)
            } else {
                None
            },
        ),
        time: args.time.map(Duration::from_secs_f64),
    };
    let mut state_written: Option<PathBuf> = None;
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
    let result = match target {
        Some(t) => super::target::render_to_target(&mut renderer, t, stop, progress)
            .map(|o| (o.report.clone(), Some(o))),
        None => renderer.render(stop, progress).map(|r| (r, None)),
    };
    if let Some(bar) = bar {
        bar.finish_and_clear();
    }
    // A failure while sampling (a lost device) still writes what was folded into the host's
    // totals before it, so a long render is not lost whole.
    // The state first, unfolded sums and all (a fold here would change the rounding of a
    // render resumed from it), then the outputs from everything.
    let result = result.and_then(|r| Ok((r, renderer.write_checkpoint()?)));
    let result = result.map(|(r, written)| {
        state_written = written;
        r
    });
    let ((mut report, outcome), sums) = match result.and_then(|r| Ok((r, renderer.sums()?))) {
        Ok(done) => done,
        Err(e) => {
            let meta = image_meta(&args, &prepared, estimator, None, vec![]);
            return Err(salvage(
                &renderer,
                e,
                &paths,
                &meta,
                (args.exposure, args.tonemap),
            ));
        }
    };
    let stats = sums.stats();
    // Samples this run's outputs hold (a shard's B − A).
    report.spp = sums.n;
    let interrupted = interrupt.is_some_and(|f| f.load(std::sync::atomic::Ordering::SeqCst));
    let mut extra = vec![];
    if renderer.sample_begin() > 0 || shard.is_some() {
        extra.push((
            "samples".to_string(),
            format!("{}..{}", renderer.sample_begin(), renderer.samples_done()),
        ));
    }
    if interrupted {
        extra.push(("incomplete".to_string(), "interrupted".to_string()));
    }
    write_render(&args, &prepared, estimator, &report, &stats, &paths, extra)?;
    if !args.quiet {
        eprintln!(
            "{}: {} spp at {}×{} in {:.2} s ({:.2} M samples/s) on {}; {}; \
             {} non-finite samples dropped",
            scene.name,
            report.spp,
            settings.width,
            settings.height,
            report.seconds,
            report.spp as f64 * pixels / report.seconds.max(1e-9) / 1e6,
            ctx.info.name,
            stats.error_summary().describe(),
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
                "target error {:.3}% ({}: {}), reached {:.3}%: stopped by {}",
                100.0 * o.target.value,
                o.target.metric.name(),
                o.target.metric.describe(),
                100.0 * o.reached,
                o.stopped_by.describe()
            );
        }
        for p in &paths {
            eprintln!("wrote {}", p.display());
        }
        if let Some(p) = &state_written {
            eprintln!(
                "wrote the render state {} (samples {}..{})",
                p.display(),
                renderer.sample_begin(),
                renderer.samples_done()
            );
        }
    }
    if interrupted {
        let (from, to) = (renderer.sample_begin(), renderer.samples_done());
        match state_written {
            Some(p) => bail!(
                "interrupted by a signal after samples {from}..{to} of every pixel: the state is \
                 in {0} and the outputs were written; to finish, run the same command with \
                 --resume {0}",
                p.display()
            ),
            None => bail!(
                "interrupted by a signal after samples {from}..{to} of every pixel: the outputs \
                 were written, the state could not be (see the warning above)"
            ),
        }
    }
    Ok(())
}

/// `render --adaptive`: the adaptive passes (src/render/adaptive.rs), then written as `render`
/// writes, with the mode and its figures as attributes.
fn render_adaptive(
    args: &RenderArgs,
    prepared: &PreparedScene,
    camera: &Camera,
    settings: &RenderSettings,
    mode: super::adaptive::AdaptiveMode,
    target: Option<super::target::TargetError>,
    paths: &[PathBuf],
) -> Result<()> {
    use super::adaptive::{self, AdaptiveGoal};
    // As for uniform renders: 64 spp without any goal, and a target alone stops at
    // TARGET_DEFAULT_MAX_SPP (here a mean) at the latest.
    let goal = AdaptiveGoal {
        spp: args.spp.or(match (args.time, target) {
            (None, None) => Some(64),
            (None, Some(_)) => Some(super::target::TARGET_DEFAULT_MAX_SPP),
            _ => None,
        }),
        time: args.time.map(Duration::from_secs_f64),
        target,
    };
    adaptive::check(settings.sampler, &goal)?;
    let mut renderer = Renderer::adaptive(prepared, camera, settings)?;
    let outcome = adaptive::render_adaptive(&mut renderer, mode, goal, |_| {})?;
    let stats = renderer.sums()?.stats();
    let extra = vec![
        ("adaptive".to_string(), mode.name().to_string()),
        (
            "adaptive_pilot_spp".to_string(),
            outcome.pilot_spp.to_string(),
        ),
        (
            "adaptive_cost_spp".to_string(),
            format!("{:.3}", outcome.cost_spp),
        ),
    ];
    let estimator = Estimator::default();
    write_render(
        args,
        prepared,
        estimator,
        &outcome.report,
        &stats,
        paths,
        extra,
    )?;
    if !args.quiet {
        let pixels = settings.width as f64 * settings.height as f64;
        eprintln!(
            "{}: adaptive ({}, {}), {} spp on average ({}..{} per pixel; {:.1} spp drawn with \
             the pilot's {}) at {}×{} in {:.2} s ({:.2} M samples/s) on {}; {}; stopped by {}",
            prepared.scene.name,
            mode.name(),
            if mode.unbiased() {
                "unbiased"
            } else {
                "biased"
            },
            outcome.report.spp,
            outcome.min_count,
            outcome.max_count,
            outcome.cost_spp,
            outcome.pilot_spp,
            settings.width,
            settings.height,
            outcome.report.seconds,
            outcome.cost_spp * pixels / outcome.report.seconds.max(1e-9) / 1e6,
            prepared.ctx.info.name,
            stats.error_summary().describe(),
            outcome.stopped_by.describe()
        );
        for p in paths {
            eprintln!("wrote {}", p.display());
        }
    }
    Ok(())
}

/// Writes a render's outputs with its metadata (plus `extra` attributes) and warns about
/// dropped samples: what `render` does after sampling, tiled or not.
fn write_render(
    args: &RenderArgs,
    prepared: &PreparedScene,
    estimator: crate::integrator::Estimator,
    report: &crate::render::RenderReport,
    stats: &crate::stats::PixelStats,
    paths: &[PathBuf],
    extra: Vec<(String, String)>,
) -> Result<()> {
    let meta = image_meta(args, prepared, estimator, Some(report), extra);
    output::write_outputs(paths, stats, &meta, args.exposure, args.tonemap)
        .with_context(|| "writing the output failed")?;
    if report.dropped_samples > 0 {
        log::warn!(
            "{} samples were not finite and were dropped",
            report.dropped_samples
        );
    }
    Ok(())
}

/// What the output files record about a render (`report`: its figures, when it finished).
fn image_meta(
    args: &RenderArgs,
    prepared: &PreparedScene,
    estimator: crate::integrator::Estimator,
    report: Option<&crate::render::RenderReport>,
    extra: Vec<(String, String)>,
) -> ImageMeta {
    ImageMeta {
        spp: report.map_or(0, |r| r.spp),
        seconds: report.map_or(0.0, |r| r.seconds),
        seed: args.path.seed as u64,
        adapter: prepared.ctx.info.name.clone(),
        scene: prepared.scene.name.clone(),
        extra: [
            ("max_depth".to_string(), args.path.max_depth.to_string()),
            ("integrator".to_string(), estimator.name()),
            (
                "sampler".to_string(),
                args.technique.sampler.name().to_string(),
            ),
        ]
        .into_iter()
        .chain(extra)
        .chain(
            report
                .and_then(|r| r.gpu_seconds)
                .map(|g| ("gpu_seconds".to_string(), format!("{g:.6}"))),
        )
        .collect(),
    }
}

/// After a render failed with `error` (a lost device, say): writes the samples already folded
/// into the host's f64 totals to `paths` and returns the error, now saying what was written.
/// With nothing folded yet, nothing is written (an empty image would read as a black render).
pub fn salvage(
    renderer: &Renderer,
    error: anyhow::Error,
    paths: &[PathBuf],
    meta: &ImageMeta,
    (exposure, tonemap): (f32, crate::output::Tonemap),
) -> anyhow::Error {
    let sums = renderer.folded();
    if sums.n == 0 {
        return error.context(format!(
            "the render failed after {} samples per pixel, none of them read back yet: no output \
             was written",
            renderer.samples_done()
        ));
    }
    let meta = ImageMeta {
        spp: sums.n,
        extra: meta
            .extra
            .iter()
            .cloned()
            .chain([("incomplete".to_string(), "render failed".to_string())])
            .collect(),
        ..meta.clone()
    };
    let names: Vec<String> = paths.iter().map(|p| p.display().to_string()).collect();
    match output::write_outputs(paths, &sums.stats(), &meta, exposure, tonemap) {
        Ok(()) => error.context(format!(
            "the render failed after {} samples per pixel; the {} read back before the failure \
             were written to {}",
            renderer.samples_done(),
            sums.n,
            names.join(", ")
        )),
        Err(w) => error.context(format!(
            "the render failed, and writing the {} samples per pixel read back before it failed \
             too: {w:#}",
            sums.n
        )),
    }
}

/// `render` of an image larger than one storage binding holds: tile after tile
/// ([`Renderer::render_tiled_stats`] stitches the tiles into one image), then written as `render`
/// writes. The path integrator and a sample count only (a tile is rendered to its end before the
/// next starts, so `--time` and `--target-error` have no meaning here).
fn render_in_tiles(
    args: &RenderArgs,
    prepared: &PreparedScene,
    camera: &Camera,
    settings: &RenderSettings,
    estimator: Estimator,
    paths: &[PathBuf],
) -> Result<()> {
    let ctx = prepared.ctx;
    let scene = &prepared.scene;
    let (w, h) = (settings.width, settings.height);
    if estimator != Estimator::default() {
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
    let (full, report, tiles) =
        Renderer::render_tiled_stats(prepared, camera, settings, spp, args.tile_pixels)?;
    let extra = vec![("tile_count".to_string(), tiles.to_string())];
    write_render(args, prepared, estimator, &report, &full, paths, extra)?;
    if !args.quiet {
        eprintln!(
            "{}: {spp} spp at {w}×{h} in {tiles} tiles, {:.2} s ({:.2} M samples/s) on {}; \
             {}; {} non-finite samples dropped",
            scene.name,
            report.seconds,
            spp as f64 * pixels as f64 / report.seconds.max(1e-9) / 1e6,
            ctx.info.name,
            full.error_summary().describe(),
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
