//! Progressive rendering: upload the scene and its BVH, run passes of the path-tracing kernel
//! that accumulate on the GPU, and read the sums back only to write output or report.
//!
//! ## Precision over millions of samples
//! The sums are kept in two levels. The GPU holds f32 sums of the samples (and of their squares)
//! taken since the last fold; every [`FOLD_ADDITIONS`] additions to an entry (see there) the host
//! reads them, adds them to its f64 totals and clears them. An entry's relative rounding error so
//! stays below 1e-6 however long the render runs, and the f64 totals carry the rest. Emission is
//! uploaded divided by a power of two ([`radiance_scale`]) that the fold multiplies back. The
//! sample count is an integer (`u64`) on the host.

pub mod adaptive;
pub mod bench;
pub mod cli;
mod extreme;
pub mod interactive;
pub mod kernel;
pub mod merge;
mod pacing;
mod prepared;
pub mod scene_data;
pub mod state;
pub mod target;
mod timer;

pub use extreme::{radiance_scale, tile_size, TileRect, DEFAULT_TILE_PIXELS};
pub use pacing::{Pacer, Pacing, GPU_TARGET};
pub use prepared::{bvh_split, kernel_positions, render_origin, PreparedScene};

use crate::bsdf::albedo_table::BINDING as ALBEDO_BINDING;
use crate::bvh::BINDING_TRI_TAILS as BVH_TRI_TAILS;
use crate::gpu::util::{read_pod, storage_buffer_zeroed};
use crate::gpu::GpuContext;
use crate::integrator::Estimator;
use crate::sampler::SamplerKind;
use crate::scene::Camera;
use crate::stats::PixelSums;
use crate::texture::{
    BINDING_SLOTS as TEX_SLOTS, BINDING_TEXELS as TEX_TEXELS,
    BINDING_TRI_ATTRIBUTES as TEX_ATTRIBUTES,
};
use anyhow::{bail, Result};
use kernel::{KernelFeatures, KernelOptions, Params};
use std::time::{Duration, Instant};
use timer::GpuTimer;

/// f32 additions an accumulator entry takes between two folds of the GPU's sums into the host's
/// f64 totals: one per dispatch of up to [`DISPATCH_SPP`] samples, so a fold every
/// `FOLD_ADDITIONS × DISPATCH_SPP × slices` samples per pixel (256 with one slice) with whole
/// dispatches, and sooner with passes of fewer samples (the host counts additions). 32 additions
/// keep the rounding below 1e-6 relative even for a constant sample value, where rounding errors
/// do not cancel (a fold every 4096 samples, 512 additions, gave 4e-6; tests/stress.rs case 7).
pub const FOLD_ADDITIONS: u64 = 32;

/// Most sample slices: small images run up to this many workgroups per pixel in one dispatch
/// (slice z takes samples 8z..8z+7 of the dispatch into its own accumulator rows, which the fold
/// adds up in f64), so that millions of samples per pixel do not take millions of dispatches.
pub const MAX_SLICES: u32 = 1024;

/// Images of at least this many pixels run one slice (one workgroup per 8 pixels).
pub const SLICE_PIXELS: u64 = 1 << 16;

/// Most samples per pixel in one pass: llvmpipe ends any shader loop after 65 535 iterations,
/// and short passes keep `--time` responsive.
pub const MAX_PASS_SPP: u32 = 256;

/// Most samples per pixel of one render: the kernels index a pixel's samples with a u32.
pub const MAX_SPP: u64 = 1 << 32;

/// Samples per pixel of one dispatch: a workgroup covers 8 pixels × 8 samples (one path per
/// invocation, or in the refill layout one invocation per pixel; shaders/render/entry.wgsl).
pub const DISPATCH_SPP: u32 = crate::shader::LANES;

/// Largest image: a dispatch has at most 65 535 workgroups per dimension, a workgroup covers 8
/// pixels of a row.
pub const MAX_WIDTH: u32 = 65_535 * 8;
pub const MAX_HEIGHT: u32 = 65_535;

/// How a render is set up (the stopping rule is given to [`Renderer::render`]).
#[derive(Clone, Debug)]
pub struct RenderSettings {
    pub width: u32,
    pub height: u32,
    /// Path segments, Mitsuba's convention: 1 = emitters seen directly, 2 = direct lighting.
    pub max_depth: u32,
    pub seed: u32,
    /// Russian roulette from this depth on; `None` turns it off.
    pub rr_depth: Option<u32>,
    /// Samples per pixel in one pass; `None` picks a fixed value from the image size, so that the
    /// same settings always split the same way (and give the same image bit for bit).
    pub pass_spp: Option<u32>,
    /// Count rays on the GPU (for `bench`).
    pub count_rays: bool,
    /// Force the general kernel with every feature compiled in.
    pub general_kernel: bool,
    pub sampler: SamplerKind,
    /// How submissions are sized (see `pacing.rs`): by default a GPU's take about
    /// [`GPU_TARGET`] each, whatever the scene and image size.
    pub pacing: Pacing,
}

impl Default for RenderSettings {
    fn default() -> Self {
        RenderSettings {
            width: 512,
            height: 512,
            max_depth: 8,
            seed: 0,
            rr_depth: Some(4),
            pass_spp: None,
            count_rays: false,
            general_kernel: false,
            sampler: SamplerKind::default(),
            pacing: Pacing::Auto,
        }
    }
}

/// When a progressive render stops: at `spp` samples per pixel or after `time`, whichever
/// comes first (at least one must be given).
#[derive(Clone, Copy, Debug, Default)]
pub struct Stop {
    pub spp: Option<u64>,
    pub time: Option<Duration>,
}

/// What a finished render reports.
#[derive(Clone, Debug)]
pub struct RenderReport {
    pub spp: u64,
    pub seconds: f64,
    /// Seconds of the first dispatch, which includes the driver's shader compile.
    pub compile_seconds: f64,
    pub rays: u64,
    pub dropped_samples: u64,
    /// Device seconds of this render's passes, from timestamp queries; `None` where the adapter
    /// has none (see `timer.rs`).
    pub gpu_seconds: Option<f64>,
}

pub struct Renderer<'a> {
    ctx: &'a GpuContext,
    /// The scene it renders.
    pub prepared: &'a PreparedScene<'a>,
    pipeline: wgpu::ComputePipeline,
    bind_groups: [wgpu::BindGroup; 2],
    params_buf: wgpu::Buffer,
    /// Parameters of every dispatch of a pass, copied into `params_buf` before each.
    params_staging: wgpu::Buffer,
    /// GPU f32 sums since the last fold: samples, squares.
    accum: [wgpu::Buffer; 2],
    /// Host f64 totals of everything folded so far.
    totals: PixelSums,
    /// Samples per pixel in `accum` not yet folded into `totals`.
    unfolded: u64,
    /// f32 additions each slice's entries received since the last fold: a pass smaller than a
    /// workgroup's 8 samples still adds once, so samples alone do not bound the additions.
    additions: Vec<u32>,
    /// Folds and restarts so far: what the preview's display watches to re-upload the totals.
    pub(crate) generation: u64,
    counters: wgpu::Buffer,
    base_params: Params,
    pass_spp: u32,
    samples_done: u64,
    pub features: KernelFeatures,
    /// The integrator and strategy the kernel was built for.
    pub estimator: Estimator,
    pub kernel_bytes: usize,
    pub compile_seconds: f64,
    rays: u64,
    dropped: u64,
    timer: Option<GpuTimer>,
    /// Sample slices per dispatch (see [`MAX_SLICES`]); the accumulators hold one image each.
    slices: u32,
    /// One pixel per invocation, one sample per slice (see [`Renderer::build`]).
    pixel_major: bool,
    /// Emission is uploaded divided by this power of two ([`radiance_scale`]) and the sums are
    /// multiplied back in f64 when folded, so f32 samples and their squares stay in range.
    radiance_scale: f64,
    /// Sizes submissions from their measured time.
    pacer: Pacer,
    /// The first sample index this render holds (a shard's `A` of `--samples A..B`; 0 otherwise).
    sample_begin: u64,
    /// The sampler's planned total when it is not the stop's sample count (a shard's `--spp`).
    declared_total: Option<u64>,
    /// Writes the state at intervals (`--checkpoint`).
    checkpoint: Option<state::Checkpointer>,
    /// Set by SIGINT/SIGTERM: the render stops after the pass in flight.
    interrupt: Option<std::sync::Arc<std::sync::atomic::AtomicBool>>,
    /// Adaptive sampling (src/render/adaptive.rs).
    plan: Option<Plan>,
}

/// The buffers and bookkeeping of adaptive passes ([`Renderer::planned_pass`]).
struct Plan {
    /// Per pixel, (first sample, samples) of the pass (binding 4 of group 1).
    pixels: wgpu::Buffer,
    /// The workgroup list (binding 5; `planned_workgroup` in shaders/render/entry.wgsl): entry
    /// 0 names no run, then the runs of 8 pixels of a row (`x | row << 16`) that take samples,
    /// most first, then each dispatch's entries for the runs that take only some of its slices.
    groups: wgpu::Buffer,
    /// The pass's dispatches, in order.
    dispatches: Vec<PlannedDispatch>,
    /// Each pixel's samples in the GPU's sums not yet folded.
    pending: Vec<u64>,
    /// The refill layout's lanes share a run's samples in chunks of eight (`lane_chunk` in
    /// shaders/render/entry.wgsl): a run then takes as many dispatch samples as it has chunks,
    /// not as many as its busiest pixel has samples.
    chunked: bool,
}

/// Most workgroups in a dispatch's x dimension; a planned pass with more runs rows of this many.
const MAX_GROUPS_X: u32 = 65_535;

/// Entries of a planned pass's workgroup list: the one that names no run, one per 8 pixels of a
/// row, and the entries of runs that take only some of a dispatch's slices. A run takes some
/// but not all of them in one dispatch at most (the last it reaches), so fewer than
/// runs × (slices − 1) of those.
fn plan_group_entries(width: u32, height: u32, slices: u32) -> usize {
    1 + width.div_ceil(DISPATCH_SPP) as usize * height as usize * slices as usize
}

/// One dispatch of a planned pass: which entries of the workgroup list it runs
/// (`Params::plan_full`, `plan_partial_first`, `plan_partial_count`) and how many workgroups
/// that is, every one with samples.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct PlannedDispatch {
    /// Runs that take every slice of the dispatch: entries 1 ..= full, each `slices` workgroups.
    pub full: u32,
    /// First and number of the entries that name one run and one slice each.
    pub partial_first: u32,
    pub partial_count: u32,
    /// full × slices + partial_count: the workgroups `Renderer::submit` launches.
    pub workgroups: u32,
}

/// A planned pass's workgroup list and its dispatches (`planned_workgroup` in
/// shaders/render/entry.wgsl), from its runs `(dispatch samples, x | row << 16)`, most samples
/// first, in dispatches of `per` dispatch samples (8 per slice). Entry 0 names no run, entries
/// 1 ..= runs the runs; then, for each dispatch, one entry (run index | slice << 16) for each
/// slice of a run that reaches the dispatch but not its last slice.
pub(crate) fn planned_dispatches(
    runs: &[(u32, u32)],
    per: u32,
) -> Result<(Vec<u32>, Vec<PlannedDispatch>)> {
    let spp = runs.first().map_or(0, |r| r.0);
    let mut ids: Vec<u32> = Vec::with_capacity(1 + runs.len());
    ids.push(u32::MAX);
    ids.extend(runs.iter().map(|r| r.1));
    let mut dispatches = Vec::new();
    for d in 0..spp.div_ceil(per) {
        let zd = (spp - d * per).min(per).div_ceil(DISPATCH_SPP);
        let before = d * per / DISPATCH_SPP;
        let slices_of = |most: u32| most.div_ceil(DISPATCH_SPP).saturating_sub(before).min(zd);
        let full = runs.partition_point(|r| slices_of(r.0) == zd);
        let first = ids.len();
        for (index, r) in runs.iter().enumerate().skip(full) {
            let taken = slices_of(r.0);
            if taken == 0 {
                break;
            }
            // Only images of at most 32 768 pixels have more than one slice (`SLICE_PIXELS`),
            // and so fewer runs than 16 bits count.
            let index = 1 + index as u32;
            if index > 0xffff || taken > 0xffff {
                bail!("internal: run {index}'s {taken} slices do not fit the list's 16 bits");
            }
            ids.extend((0..taken).map(|z| index | z << 16));
        }
        let partial_count = (ids.len() - first) as u32;
        dispatches.push(PlannedDispatch {
            full: full as u32,
            partial_first: first as u32,
            partial_count,
            workgroups: full as u32 * zd + partial_count,
        });
    }
    Ok((ids, dispatches))
}

/// Checks an image size before any buffer is made.
pub fn check_size(ctx: &GpuContext, width: u32, height: u32) -> Result<()> {
    if width == 0 || height == 0 {
        bail!("image size {width}×{height}: both sides must be at least 1 pixel");
    }
    if width > MAX_WIDTH || height > MAX_HEIGHT {
        bail!("image size {width}×{height}: at most {MAX_WIDTH} pixels wide and {MAX_HEIGHT} high");
    }
    let bytes = width as u64 * height as u64 * 16;
    let limit = ctx.limits.max_storage_buffer_binding_size;
    if bytes > limit {
        bail!(
            "image size {width}×{height} needs {} MiB per accumulation buffer; {} allows {} MiB \
             per storage binding (at most {} pixels)",
            bytes >> 20,
            ctx.info.name,
            limit >> 20,
            limit / 16
        );
    }
    Ok(())
}

/// Host bytes per pixel a render holds at its peak, measured (maximum resident size of a 2048²
/// render at 1 spp minus a 16² one's, over 2048² pixels: 220 untiled, 68 tiled; `/usr/bin/time
/// -f %M pathlab render --width 2048 --height 2048 --spp 1 --max-depth 1 -o x.exr -o x.png`,
/// with `--tile-pixels 262144` for the tiled figure), rounded up. Untiled: the f64 totals
/// (64), their copy for the output (64), the statistics (44), the f32 sums read back (32, plus
/// the mapped staging copy); tiled: the whole image's statistics, the output's buffers and one
/// tile.
pub const HOST_BYTES_PER_PIXEL: u64 = 240;
pub const HOST_BYTES_PER_PIXEL_TILED: u64 = 80;

/// The memory the system can still give this process (`MemAvailable` of /proc/meminfo), or
/// `None` where that is unknown.
pub fn available_memory() -> Option<u64> {
    let info = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = info.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// Refuses an image whose host-side statistics would not fit in the memory available (before
/// anything is built or rendered), naming the size, the bytes it needs and what is available.
pub fn check_host_memory(width: u32, height: u32, tiled: bool) -> Result<()> {
    let Some(available) = available_memory() else {
        return Ok(());
    };
    check_host_memory_within(width, height, tiled, available)
}

/// [`check_host_memory`] against a given number of available bytes.
pub fn check_host_memory_within(
    width: u32,
    height: u32,
    tiled: bool,
    available: u64,
) -> Result<()> {
    let per = if tiled {
        HOST_BYTES_PER_PIXEL_TILED
    } else {
        HOST_BYTES_PER_PIXEL
    };
    let need = width as u64 * height as u64 * per;
    if need > available {
        const GIB: f64 = (1u64 << 30) as f64;
        bail!(
            "image size {width}×{height} needs about {:.1} GiB of host memory for its statistics \
             ({per} bytes per pixel{}); {:.1} GiB is available: use a smaller --width/--height",
            need as f64 / GIB,
            if tiled { ", rendered in tiles" } else { "" },
            available as f64 / GIB
        );
    }
    Ok(())
}

/// The kernel's camera for `cam`, its position relative to the render origin `shift`
/// ([`PreparedScene::shift`]).
fn camera_params(cam: &Camera, shift: glam::Vec3, width: u32, height: u32) -> Params {
    Params {
        cam_pos: (cam.position - shift).to_array(),
        tan_half_fov: (0.5 * cam.yfov).tan(),
        cam_forward: cam.forward.to_array(),
        aspect: width as f32 / height as f32,
        cam_right: cam.right().to_array(),
        cam_up: cam.up.to_array(),
        width,
        height,
        ..Default::default()
    }
}

impl<'a> Renderer<'a> {
    /// Builds the kernel variant the prepared scene needs for `settings` and runs one empty
    /// dispatch, so that the driver's compile is paid (and timed) here.
    pub fn new(
        prepared: &'a PreparedScene<'a>,
        camera: &Camera,
        settings: &RenderSettings,
    ) -> Result<Self> {
        Self::with_estimator(prepared, camera, settings, Estimator::default())
    }

    /// [`Renderer::new`] with another integrator and strategy (the estimator laboratory); the
    /// default [`Estimator`] is the path tracer `new` builds.
    pub fn with_estimator(
        prepared: &'a PreparedScene<'a>,
        camera: &Camera,
        settings: &RenderSettings,
        estimator: Estimator,
    ) -> Result<Self> {
        Self::build(
            prepared,
            camera,
            settings,
            estimator,
            KernelOptions::default(),
        )
    }

    /// A path-tracing renderer whose passes give each pixel its own samples
    /// ([`Renderer::planned_pass`]; adaptive sampling, src/render/adaptive.rs).
    pub fn adaptive(
        prepared: &'a PreparedScene<'a>,
        camera: &Camera,
        settings: &RenderSettings,
    ) -> Result<Self> {
        Self::build(
            prepared,
            camera,
            settings,
            Estimator::default(),
            KernelOptions {
                adaptive: true,
                ..KernelOptions::default()
            },
        )
    }

    /// Refuses what `settings` and `estimator` cannot do on `prepared` before anything is
    /// built, with a message saying why (and what would work).
    pub fn check(
        prepared: &PreparedScene,
        settings: &RenderSettings,
        estimator: Estimator,
    ) -> Result<()> {
        Self::checked_rect(prepared, settings, estimator).map(|_| ())
    }

    /// [`Renderer::check`], returning the scene's rectangular light when the strategy samples
    /// it.
    fn checked_rect(
        prepared: &PreparedScene,
        settings: &RenderSettings,
        estimator: Estimator,
    ) -> Result<Option<crate::scene::RectLight>> {
        let scene = &prepared.scene;
        crate::integrator::validate(estimator.integrator, estimator.strategy)
            .map_err(anyhow::Error::msg)?;
        settings
            .sampler
            .check_integrator(estimator.integrator)
            .map_err(anyhow::Error::msg)?;
        let takes_strategy = estimator.integrator.info().fixed_strategy.is_none();
        let strategy = estimator.strategy.info();
        if let Some(max) = strategy
            .max_lights
            .filter(|&m| takes_strategy && scene.area_lights.len() > m)
        {
            bail!(
                "strategy '{}' visits every light triangle per sample; {} has {} light triangles, \
                 at most {max} are supported (use light-area)",
                strategy.name,
                scene.name,
                scene.area_lights.len()
            );
        }
        let rect = if takes_strategy && estimator.strategy.needs_rect_light() {
            Some(scene.rect_light().map_err(|e| {
                anyhow::anyhow!(
                    "strategy '{}' samples one rectangular light: {e}",
                    estimator.strategy
                )
            })?)
        } else {
            None
        };
        check_size(prepared.ctx, settings.width, settings.height)?;
        check_host_memory(settings.width, settings.height, false)?;
        if settings.max_depth == 0 {
            bail!("--max-depth must be at least 1 (1 = only emitters seen directly)");
        }
        Ok(rect)
    }

    /// [`Renderer::with_estimator`] with kernel options (NaN injection for tests, the
    /// pixel-major layout for passes of under [`DISPATCH_SPP`] samples per pixel; see
    /// shaders/render/entry.wgsl).
    fn build(
        prepared: &'a PreparedScene<'a>,
        camera: &Camera,
        settings: &RenderSettings,
        estimator: Estimator,
        options: KernelOptions,
    ) -> Result<Self> {
        let ctx = prepared.ctx;
        let scene = &prepared.scene;
        let rect = Self::checked_rect(prepared, settings, estimator)?;
        // The general kernel: BVH traversal and light sampling compiled in whatever the scene
        // has; the lights from outside the triangles and the BSDF still follow the scene.
        let of_scene = KernelFeatures::of_scene(scene);
        let features = KernelFeatures {
            sampler: settings.sampler,
            ..if settings.general_kernel {
                KernelFeatures {
                    env: of_scene.env,
                    punctual: of_scene.punctual,
                    bsdf: of_scene.bsdf,
                    textures: of_scene.textures,
                    attributes: of_scene.attributes,
                    alpha: of_scene.alpha,
                    ..KernelFeatures::ALL
                }
            } else {
                of_scene
            }
        };
        if features
            .brute_force
            .is_some_and(|n| n as usize != scene.triangle_count())
        {
            bail!("internal: brute-force kernel built for another triangle count");
        }
        let options = KernelOptions {
            count_rays: settings.count_rays,
            refill: estimator.integrator.info().segments
                && !options.pixel_major
                && kernel::refill_fits(&features, settings.max_depth),
            int64: prepared.ctx.int64,
            const_lights: prepared.const_lights,
            // Empty for the scenes the brute force traces (`bvh_split`).
            hoisted: prepared.hoisted.len() as u32,
            private_materials: if prepared.material_count <= kernel::MAX_PRIVATE_MATERIALS {
                prepared.material_count
            } else {
                0
            },
            ..options
        };
        let mut composition = kernel::composition(&features, &estimator, &options)
            .map_err(|e| anyhow::anyhow!("{}: {e} (estimator {})", scene.name, estimator.name()))?;
        if let Some(module) = &prepared.brute_source {
            composition = kernel::with_brute_module(composition, &scene.name, module.clone());
        } else if features.brute_force.is_some() {
            bail!("internal: a brute-force kernel for a scene prepared without its triangles");
        }
        let kernel = composition.compose().map_err(|e| {
            anyhow::anyhow!("{}: {e:#} (estimator {})", scene.name, estimator.name())
        })?;
        let kernel_bytes = kernel.wgsl()?.len();
        let pipeline = crate::gpu::util::compute_pipeline(
            ctx,
            &format!("render kernel {}", kernel.label),
            &kernel,
            "render",
        )?;

        // Scene buffers: only those the kernel variant uses (the derived layout has no others).
        let used = kernel.used_bindings("render")?;
        let b = &prepared.buffers;
        let mut scene_entries: Vec<wgpu::BindGroupEntry> = Vec::new();
        let candidates: [(u32, Option<&wgpu::Buffer>); 12] = match features.brute_force {
            Some(_) => [
                (0, None),
                (1, None),
                (BVH_TRI_TAILS, None),
                (2, Some(&b.shade)),
                (3, Some(&b.materials)),
                (4, Some(&b.lights)),
                (5, b.env_texels.as_ref()),
                (6, b.punctual.as_ref()),
                (ALBEDO_BINDING, Some(&b.albedo_table)),
                (TEX_SLOTS, b.texture_slots.as_ref()),
                (TEX_TEXELS, b.texels.as_ref()),
                (TEX_ATTRIBUTES, b.tri_attributes.as_ref()),
            ],
            None => [
                (0, Some(&b.bvh_nodes)),
                (1, Some(&b.bvh_triangles)),
                (BVH_TRI_TAILS, Some(&b.bvh_triangle_tails)),
                (2, Some(&b.shade)),
                (3, Some(&b.materials)),
                (4, Some(&b.lights)),
                (5, b.env_texels.as_ref()),
                (6, b.punctual.as_ref()),
                (ALBEDO_BINDING, Some(&b.albedo_table)),
                (TEX_SLOTS, b.texture_slots.as_ref()),
                (TEX_TEXELS, b.texels.as_ref()),
                (TEX_ATTRIBUTES, b.tri_attributes.as_ref()),
            ],
        };
        for (binding, buffer) in candidates {
            if used.contains(&(0, binding)) {
                let buffer = buffer.ok_or_else(|| {
                    anyhow::anyhow!("internal: no scene buffer for binding {binding}")
                })?;
                scene_entries.push(entry(binding, buffer));
            }
        }

        // Accumulators, counters and parameters.
        let pixels = settings.width as u64 * settings.height as u64;
        let slices = (SLICE_PIXELS / pixels)
            .min(ctx.limits.max_storage_buffer_binding_size / (16 * pixels))
            .clamp(1, MAX_SLICES as u64) as u32;
        let acc_usage = wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST;
        let accum = [
            storage_buffer_zeroed(
                ctx,
                "accumulated sums",
                pixels * slices as u64 * 16,
                acc_usage,
            )?,
            storage_buffer_zeroed(
                ctx,
                "accumulated squares",
                pixels * slices as u64 * 16,
                acc_usage,
            )?,
        ];
        let counters = storage_buffer_zeroed(ctx, "counters", 16, acc_usage)?;
        let plan = if options.adaptive {
            let groups = plan_group_entries(settings.width, settings.height, slices) as u64;
            Some(Plan {
                pixels: storage_buffer_zeroed(
                    ctx,
                    "adaptive sampling plan",
                    pixels * 8,
                    wgpu::BufferUsages::COPY_DST,
                )?,
                groups: storage_buffer_zeroed(
                    ctx,
                    "adaptive sampling groups",
                    groups * 4,
                    wgpu::BufferUsages::COPY_DST,
                )?,
                dispatches: Vec::new(),
                pending: vec![0u64; pixels as usize],
                chunked: options.refill,
            })
        } else {
            None
        };
        // A storage buffer, not a uniform one: lavapipe inlines the values of uniform buffers
        // that steer control flow into the shader and makes a new variant whenever they change,
        // as the parameters do at every dispatch (shaders/render/common.wgsl).
        let params_buf = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("params"),
            size: std::mem::size_of::<Params>() as u64,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let params_staging = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("params of a pass"),
            size: (std::mem::size_of::<Params>() as u32 * MAX_PASS_SPP.div_ceil(DISPATCH_SPP))
                as u64,
            usage: wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut frame_entries = vec![
            entry(0, &params_buf),
            entry(1, &accum[0]),
            entry(2, &accum[1]),
            entry(3, &counters),
        ];
        if let Some(plan) = &plan {
            frame_entries.push(entry(4, &plan.pixels));
            frame_entries.push(entry(5, &plan.groups));
        }
        let bind_groups = [
            ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("scene"),
                layout: &pipeline.get_bind_group_layout(0),
                entries: &scene_entries,
            }),
            ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("frame"),
                layout: &pipeline.get_bind_group_layout(1),
                entries: &frame_entries,
            }),
        ];
        ctx.check()?;

        let radiance_scale = prepared.radiance_scale;
        let bounds = scene.bounds();
        let mut base_params =
            camera_params(camera, prepared.shift, settings.width, settings.height);
        base_params.max_depth = settings.max_depth;
        base_params.rr_depth = settings.rr_depth.unwrap_or(0);
        base_params.seed = settings.seed;
        base_params.light_count = prepared.light_count;
        base_params.slices = slices;
        base_params.scene_scale = bounds.extent().max_element().max(f32::MIN_POSITIVE);
        if let Some(env) = &scene.environment {
            if let crate::light::EnvSource::Constant(c) = &env.source {
                base_params.env_radiance = (*c * env.scale)
                    .to_array()
                    .map(|e| (e as f64 / radiance_scale) as f32);
            }
            base_params.env_rotation = env.rotation();
            base_params.env_background = env.background as u32;
            (base_params.env_width, base_params.env_height) = prepared.env_size;
        }
        base_params.env_light_prob = prepared.light_choice.env;
        base_params.punctual_prob = prepared.light_choice.punctual;
        base_params.punctual_count = prepared.punctual_count;
        if let Some(r) = rect {
            base_params.rect_corner = (r.corner - prepared.shift).to_array();
            base_params.rect_edge_u = r.edge_u.to_array();
            base_params.rect_edge_v = r.edge_v.to_array();
            base_params.rect_normal = r.normal.to_array();
            base_params.rect_area = r.area;
            // In the same units as the uploaded materials (a power of two: exact).
            base_params.rect_emission = r
                .emission
                .to_array()
                .map(|e| (e as f64 / radiance_scale) as f32);
            base_params.rect_two_sided = r.two_sided as u32;
        }

        // About a million samples per pass by default, in whole dispatches.
        let pixel_major = options.pixel_major;
        let per_dispatch = if pixel_major { 1 } else { DISPATCH_SPP } * slices;
        let max_pass = MAX_PASS_SPP / DISPATCH_SPP * per_dispatch;
        let pass_spp = settings
            .pass_spp
            .unwrap_or_else(|| {
                let k = (1u64 << 20).div_ceil(pixels).clamp(1, max_pass as u64) as u32;
                k.div_ceil(DISPATCH_SPP) * DISPATCH_SPP
            })
            .clamp(1, max_pass);
        let mut r = Renderer {
            ctx,
            prepared,
            pipeline,
            bind_groups,
            params_buf,
            params_staging,
            accum,
            totals: PixelSums::zeros(settings.width, settings.height),
            unfolded: 0,
            additions: vec![0; slices as usize],
            generation: 0,
            counters,
            base_params,
            pass_spp,
            samples_done: 0,
            features,
            estimator,
            kernel_bytes,
            compile_seconds: 0.0,
            rays: 0,
            dropped: 0,
            timer: GpuTimer::new(ctx),
            slices,
            pixel_major,
            radiance_scale,
            pacer: Pacer::new(settings.pacing.target(ctx.is_cpu())),
            sample_begin: 0,
            declared_total: None,
            checkpoint: None,
            interrupt: None,
            plan,
        };
        let t = Instant::now();
        r.dispatch(0)?;
        ctx.wait()?;
        r.compile_seconds = t.elapsed().as_secs_f64();
        Ok(r)
    }

    pub fn samples_done(&self) -> u64 {
        self.samples_done
    }

    /// The first sample index this render holds (see [`Renderer::start_at`]).
    pub fn sample_begin(&self) -> u64 {
        self.sample_begin
    }

    /// Starts at sample index `first` instead of 0 (a shard of `--samples first..`): the samples
    /// are those of one render of the same settings from that index on. Before the first pass.
    pub fn start_at(&mut self, first: u64) -> Result<()> {
        if self.samples_done != 0 || self.unfolded != 0 {
            bail!("internal: a render picks its first sample before its first pass");
        }
        self.samples_done = first;
        self.sample_begin = first;
        Ok(())
    }

    /// Plans `total` samples per pixel for the sampler (the kernels' `total_spp`) whatever the
    /// stop says: a shard places its samples as part of the whole render's set.
    pub fn set_declared_total(&mut self, total: Option<u64>) {
        self.declared_total = total;
    }

    /// Writes the state with `checkpoint` between passes from now on.
    pub fn set_checkpoint(&mut self, checkpoint: Option<state::Checkpointer>) {
        self.checkpoint = checkpoint;
    }

    /// The checkpoint writer, if any.
    pub fn checkpoint_mut(&mut self) -> Option<&mut state::Checkpointer> {
        self.checkpoint.as_mut()
    }

    /// Stops the render after the pass in flight once `flag` is set (a signal handler's flag).
    pub fn set_interrupt(&mut self, flag: std::sync::Arc<std::sync::atomic::AtomicBool>) {
        self.interrupt = Some(flag);
    }

    /// Whether the interrupt flag is set.
    pub fn interrupted(&self) -> bool {
        self.interrupt
            .as_ref()
            .is_some_and(|f| f.load(std::sync::atomic::Ordering::SeqCst))
    }

    pub fn pass_spp(&self) -> u32 {
        self.pass_spp
    }

    /// Device seconds of every pass so far (timestamp queries); `None` without them.
    pub fn gpu_seconds(&self) -> Option<f64> {
        self.timer.as_ref().map(|t| t.seconds)
    }

    /// Folds plus restarts so far (each changes the host's totals).
    pub fn generation(&self) -> u64 {
        self.generation
    }

    /// Whether a fold is due: `fold_spp` samples since the last, or an entry that received
    /// [`FOLD_ADDITIONS`] additions (passes of under 8 samples per pixel).
    pub(crate) fn fold_due(&self) -> bool {
        self.unfolded == self.fold_spp()
            || self.additions.iter().any(|&a| a as u64 >= FOLD_ADDITIONS)
    }

    /// Samples per pixel between two folds (whole dispatches).
    fn fold_spp(&self) -> u64 {
        FOLD_ADDITIONS * self.per_dispatch() as u64
    }

    /// Samples per pixel one dispatch takes.
    fn per_dispatch(&self) -> u32 {
        if self.pixel_major {
            self.slices
        } else {
            DISPATCH_SPP * self.slices
        }
    }

    /// Dispatch `i` of the planned pass in flight (none without a plan, or past its last
    /// dispatch, as for the compile dispatch).
    fn planned(&self, i: usize) -> PlannedDispatch {
        self.plan
            .as_ref()
            .and_then(|plan| plan.dispatches.get(i).copied())
            .unwrap_or_default()
    }

    /// Submits one pass of `spp` samples per pixel (0 runs the kernel without sampling): one
    /// dispatch per [`DISPATCH_SPP`] × slices samples, each after a copy of its own parameters.
    fn dispatch(&mut self, spp: u32) -> Result<()> {
        self.submit(spp, 0, self.base_params.height, true)?;
        self.samples_done += spp as u64;
        Ok(())
    }

    /// The submissions' pacer (its measured history).
    pub fn pacer(&self) -> &Pacer {
        &self.pacer
    }

    /// Most samples per pixel the next pass may take: whole dispatches the pacer allows.
    fn paced_spp(&self) -> u64 {
        if self.pacer.target().is_none() {
            return u64::MAX;
        }
        let per = self.per_dispatch();
        let d = self.pass_spp.div_ceil(per);
        let (w, h) = (self.base_params.width, self.base_params.height);
        self.pacer.next(d, per, w, h).dispatches as u64 * per as u64
    }

    /// A pass of `spp` samples per pixel as the pacer sizes it: tiles of rows, each submitted
    /// and waited for and timed. Unpaced, the one submission of [`Renderer::dispatch`].
    fn paced_dispatch(&mut self, spp: u32) -> Result<()> {
        if self.pacer.target().is_none() {
            return self.dispatch(spp);
        }
        self.paced_rows(spp)?;
        self.samples_done += spp as u64;
        Ok(())
    }

    /// The submissions of a pass of `spp` samples per pixel, tiles of rows as the pacer sizes
    /// them, each waited for and timed (the sample count is the caller's to keep).
    fn paced_rows(&mut self, spp: u32) -> Result<()> {
        let per = self.per_dispatch();
        let d = spp.div_ceil(per).max(1);
        let (w, h) = (self.base_params.width, self.base_params.height);
        let mut first = 0;
        while first < h {
            let n = self.pacer.next(d, per, w, h).rows.min(h - first);
            let t = Instant::now();
            self.submit(spp, first, n, true)?;
            self.ctx.wait()?;
            self.pacer
                .record(d as f64 * n as f64, t.elapsed().as_secs_f64());
            if let Some(t) = self.timer.as_mut() {
                t.collect(self.ctx)?;
            }
            first += n;
        }
        Ok(())
    }

    /// Most samples any pixel may take in one planned pass ([`Renderer::planned_pass`]): what
    /// one pass's dispatches hold, and what keeps the pass within one fold.
    pub(crate) fn planned_room(&self) -> u32 {
        let max_pass = MAX_PASS_SPP / DISPATCH_SPP * self.per_dispatch();
        // Whole chunks of eight, so that a run's chunks fit too (a planned pass folds when
        // fewer than eight are left).
        let room = (self.fold_spp() - self.unfolded).min(max_pass as u64) as u32;
        room / DISPATCH_SPP * DISPATCH_SPP
    }

    /// One adaptive pass: pixel i takes samples `plan[i][0] .. plan[i][0] + plan[i][1]` of its
    /// sequence (at most [`Renderer::planned_room`] of them), the others none. The renderer
    /// must have been built with [`Renderer::adaptive`].
    pub(crate) fn planned_pass(&mut self, plan: &[[u32; 2]]) -> Result<()> {
        let room = self.planned_room();
        let per = self.per_dispatch();
        let (width, height) = (self.base_params.width, self.base_params.height);
        let Some(state) = self.plan.as_mut() else {
            bail!("internal: a planned pass on a renderer built without a plan");
        };
        if plan.len() != state.pending.len() {
            bail!(
                "internal: a plan of {} pixels for an image of {}",
                plan.len(),
                state.pending.len()
            );
        }
        let spp = plan.iter().map(|p| p[1]).max().unwrap_or(0);
        if spp == 0 {
            return Ok(());
        }
        if plan.iter().any(|p| p[0].checked_add(p[1]).is_none()) {
            bail!("more than 2^32 samples per pixel are not supported");
        }
        if spp > room {
            bail!("internal: a planned pass of {spp} samples in a pixel, at most {room} fit");
        }
        // The runs with samples to take, most first, so that the runs that reach a dispatch
        // are a prefix of the list. A run takes the dispatch samples of its busiest pixel, or
        // with chunks its chunk count (at most `room` either way, as `room` is whole chunks);
        // slice z of dispatch d covers its dispatch samples (d · per + 8 z) + 0..8.
        let columns = width.div_ceil(DISPATCH_SPP);
        let mut groups: Vec<(u32, u32)> = Vec::new();
        for row in 0..height {
            for gx in 0..columns {
                let first = (row * width + gx * DISPATCH_SPP) as usize;
                let last = (first + DISPATCH_SPP as usize).min(((row + 1) * width) as usize);
                let run = plan[first..last].iter().map(|p| p[1]);
                let most = if state.chunked {
                    run.map(|n| n.div_ceil(DISPATCH_SPP)).sum()
                } else {
                    run.max().unwrap_or(0)
                };
                if most > 0 {
                    groups.push((most, gx | row << 16));
                }
            }
        }
        groups.sort_by(|a, b| b.0.cmp(&a.0).then(a.1.cmp(&b.1)));
        // The pass's dispatch samples: its first (busiest) run's.
        let spp = groups.first().map_or(0, |g| g.0);
        let (ids, dispatches) = planned_dispatches(&groups, per)?;
        state.dispatches = dispatches;
        if ids.len() > plan_group_entries(width, height, self.slices) {
            bail!(
                "internal: a planned pass's list of {} entries overflows its buffer",
                ids.len()
            );
        }
        self.ctx
            .queue
            .write_buffer(&state.pixels, 0, bytemuck::cast_slice(plan));
        self.ctx
            .queue
            .write_buffer(&state.groups, 0, bytemuck::cast_slice(&ids));
        for (p, q) in state.pending.iter_mut().zip(plan) {
            *p += q[1] as u64;
        }
        self.submit(spp, 0, height, true)?;
        self.unfolded += spp as u64;
        if self.fold_due() || self.fold_spp() - self.unfolded < DISPATCH_SPP as u64 {
            self.fold()?;
        }
        self.ctx.wait()?;
        if let Some(t) = self.timer.as_mut() {
            t.collect(self.ctx)?;
        }
        Ok(())
    }

    /// The dispatches of a pass of `spp` samples per pixel over rows `first..first + rows`
    /// (the whole image for `render`; tiles of rows for the preview, which then sees the same
    /// dispatches, parameters and summation order); `timed` writes timestamps for the pass.
    pub(crate) fn submit(&mut self, spp: u32, first: u32, rows: u32, timed: bool) -> Result<()> {
        // A planned pass's dispatches count from the pass's start; the plan holds each pixel's
        // first sample.
        let done = if self.plan.is_some() {
            0
        } else {
            self.samples_done
        };
        let Some(base) = u32::try_from(done + spp as u64).ok().map(|_| done as u32) else {
            bail!("more than 2^32 samples per pixel are not supported");
        };
        let per = self.per_dispatch();
        let n = spp.div_ceil(per).max(1);
        let all: Vec<Params> = (0..n)
            .map(|i| {
                let d = self.planned(i as usize);
                Params {
                    spp: (spp - (i * per).min(spp)).min(per),
                    sample_base: base + i * per,
                    row_offset: first,
                    plan_full: d.full,
                    plan_partial_first: d.partial_first,
                    plan_partial_count: d.partial_count,
                    ..self.base_params
                }
            })
            .collect();
        self.ctx
            .queue
            .write_buffer(&self.params_staging, 0, bytemuck::cast_slice(&all));
        let size = std::mem::size_of::<Params>() as u64;
        let mut enc = self
            .ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("pass"),
            });
        // The additions each slice receives (the kernel's slice of sample j is (j / 8 + z) mod
        // slices, or z in the pixel-major layout); the first tile of rows counts for all.
        if first == 0 {
            let slices = self.slices;
            for p in &all {
                let touched = if self.pixel_major {
                    p.spp
                } else {
                    p.spp.div_ceil(DISPATCH_SPP)
                };
                for z in 0..touched {
                    let slice = if self.pixel_major {
                        z
                    } else {
                        (p.sample_base / DISPATCH_SPP + z) % slices
                    };
                    self.additions[slice as usize] += 1;
                }
            }
        }
        // The compile dispatch (spp 0) is not timed.
        let timer = self.timer.as_mut().filter(|_| spp > 0 && timed);
        for (i, p) in all.iter().enumerate() {
            let i = i as u64;
            enc.copy_buffer_to_buffer(&self.params_staging, i * size, &self.params_buf, 0, size);
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("render dispatch"),
                timestamp_writes: timer.as_ref().and_then(|t| t.writes(i, n as u64)),
            });
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &self.bind_groups[0], &[]);
            pass.set_bind_group(1, &self.bind_groups[1], &[]);
            let (columns, slices) = if self.pixel_major {
                (DISPATCH_SPP * DISPATCH_SPP, p.spp.max(1))
            } else {
                (DISPATCH_SPP, p.spp.div_ceil(DISPATCH_SPP).max(1))
            };
            match &self.plan {
                // A planned pass runs the workgroups with samples left, from the group list:
                // every slice of the first runs, then single slices of the others.
                Some(plan) if spp > 0 => {
                    let groups = plan.dispatches.get(i as usize).map_or(0, |d| d.workgroups);
                    if groups > 0 {
                        let x = groups.min(MAX_GROUPS_X);
                        pass.dispatch_workgroups(x, groups.div_ceil(x), 1);
                    }
                }
                _ => {
                    pass.dispatch_workgroups(self.base_params.width.div_ceil(columns), rows, slices)
                }
            }
        }
        if let Some(t) = timer {
            t.resolve(&mut enc);
        }
        self.ctx.queue.submit([enc.finish()]);
        Ok(())
    }

    /// Renders until `spp` samples per pixel, without progress reports.
    pub fn render_spp(&mut self, spp: u64) -> Result<RenderReport> {
        self.render(
            Stop {
                spp: Some(spp),
                time: None,
            },
            |_| {},
        )
    }

    /// Renders until `stop`, calling `progress(samples_done)` after each pass.
    pub fn render(&mut self, stop: Stop, mut progress: impl FnMut(u64)) -> Result<RenderReport> {
        if stop.spp.is_none() && stop.time.is_none() {
            bail!("a render needs a stopping rule: a sample count, a time limit or both");
        }
        if self.plan.is_some() {
            bail!("internal: an adaptive renderer renders through render::adaptive");
        }
        if let Some(n) = stop.spp.filter(|&n| n > MAX_SPP) {
            bail!(
                "{n} samples per pixel: at most {MAX_SPP} (the kernels' sample index is 32 bits)"
            );
        }
        self.base_params.total_spp = self
            .declared_total
            .or(stop.spp)
            .map_or(0, |n| n.min(u32::MAX as u64) as u32);
        let start = Instant::now();
        let gpu_start = self.timer.as_ref().map(|t| t.seconds);
        loop {
            let remaining = stop.spp.map(|n| n.saturating_sub(self.samples_done));
            // A time-limited render stops at the last sample index the kernels can address.
            if remaining == Some(0) || self.samples_done >= MAX_SPP {
                break;
            }
            if let Some(t) = stop.time {
                if start.elapsed() >= t && self.samples_done > self.sample_begin {
                    break;
                }
            }
            let room = self.fold_spp() - self.unfolded;
            let k = remaining
                .map_or(self.pass_spp as u64, |r| r.min(self.pass_spp as u64))
                .min(room)
                .min(self.paced_spp())
                .min(self.timed_spp(stop.time, start.elapsed()));
            self.paced_dispatch(k as u32)?;
            self.unfolded += k;
            if self.fold_due() {
                self.fold()?;
            }
            self.ctx.wait()?;
            if let Some(t) = self.timer.as_mut() {
                t.collect(self.ctx)?;
            }
            progress(self.samples_done);
            if let Some(mut c) = self.checkpoint.take() {
                let written = c.after_pass(self);
                self.checkpoint = Some(c);
                written?;
            }
            if self.interrupted() {
                break;
            }
        }
        self.read_counters()?;
        Ok(RenderReport {
            spp: self.samples_done,
            seconds: start.elapsed().as_secs_f64(),
            compile_seconds: self.compile_seconds,
            rays: self.rays,
            dropped_samples: self.dropped,
            gpu_seconds: gpu_start
                .zip(self.timer.as_ref())
                .map(|(s, t)| t.seconds - s),
        })
    }

    /// Most samples per pixel the next pass of a render limited to `limit` may take, `elapsed`
    /// into it: a small image's pass of thousands of samples per pixel would overrun a short
    /// `--time` by seconds, so the first pass takes one row of workgroups' samples
    /// ([`DISPATCH_SPP`]) and each later one at most what the time left allows at the rate
    /// measured so far, and at most twice the samples already taken.
    fn timed_spp(&self, limit: Option<Duration>, elapsed: Duration) -> u64 {
        let Some(limit) = limit else {
            return u64::MAX;
        };
        let done = self.samples_done;
        if done == 0 {
            return DISPATCH_SPP as u64;
        }
        let rate = elapsed.as_secs_f64() / done as f64;
        let left = limit.saturating_sub(elapsed).as_secs_f64();
        let fits = if rate > 0.0 {
            (left / rate) as u64
        } else {
            u64::MAX
        };
        fits.min(2 * done).max(DISPATCH_SPP as u64)
    }

    /// Adds the GPU counters to the running totals and clears them.
    fn read_counters(&mut self) -> Result<()> {
        let c: Vec<u32> = read_pod(self.ctx, &self.counters, 4)?;
        self.rays += c[0] as u64;
        self.dropped += c[1] as u64;
        self.ctx.queue.write_buffer(&self.counters, 0, &[0u8; 16]);
        Ok(())
    }

    /// Adds the GPU's f32 sums to the host's f64 totals and clears them on the GPU.
    fn fold(&mut self) -> Result<()> {
        if self.unfolded == 0 {
            return Ok(());
        }
        let mut totals = std::mem::replace(&mut self.totals, PixelSums::zeros(0, 0));
        self.add_gpu_sums(&mut totals)?;
        self.totals = totals;
        self.unfolded = 0;
        self.additions.fill(0);
        if let Some(plan) = self.plan.as_mut() {
            plan.pending.fill(0);
        }
        self.generation += 1;
        let mut enc = self
            .ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("fold"),
            });
        for b in &self.accum {
            enc.clear_buffer(b, 0, None);
        }
        self.ctx.queue.submit([enc.finish()]);
        self.ctx.wait()
    }

    /// Adds the GPU's f32 sums (every slice, times the radiance scale) to `totals` in f64,
    /// leaving the GPU's buffers as they are.
    pub(crate) fn add_gpu_sums(&self, totals: &mut PixelSums) -> Result<()> {
        let m = totals.sum.len() * self.slices as usize;
        let s: Vec<[f32; 4]> = read_pod(self.ctx, &self.accum[0], m)?;
        let q: Vec<[f32; 4]> = read_pod(self.ctx, &self.accum[1], m)?;
        fold_slices(
            totals,
            &s,
            &q,
            self.slices,
            self.radiance_scale,
            // A planned pass's counts are per pixel (below).
            if self.plan.is_some() {
                0
            } else {
                self.unfolded
            },
        );
        if let Some(plan) = &self.plan {
            totals.add_counts(&plan.pending);
        }
        Ok(())
    }

    /// All samples so far as f64 sums (folding what the GPU holds).
    pub fn sums(&mut self) -> Result<PixelSums> {
        self.fold()?;
        Ok(self.totals.clone())
    }
}

/// The fold: adds the GPU's f32 sums `s` and squares `q` (`slices` copies of the image, one
/// after another) of `unfolded` samples per pixel to `totals` in f64, times `scale` (squares:
/// `scale²`), slice by slice in order. The renderer and the state files' merge share it, so a
/// state's partial sums fold exactly as the render would have folded them.
pub(crate) fn fold_slices(
    totals: &mut PixelSums,
    s: &[[f32; 4]],
    q: &[[f32; 4]],
    slices: u32,
    scale: f64,
    unfolded: u64,
) {
    let n = totals.sum.len();
    for (sums, gpu, k) in [
        (&mut totals.sum, s, scale),
        (&mut totals.sum_sq, q, scale * scale),
    ] {
        for (i, t) in sums.iter_mut().enumerate() {
            for z in 0..slices as usize {
                for c in 0..4 {
                    t[c] += gpu[z * n + i][c] as f64 * k;
                }
            }
        }
    }
    totals.n += unfolded;
}

fn entry(binding: u32, buffer: &wgpu::Buffer) -> wgpu::BindGroupEntry<'_> {
    wgpu::BindGroupEntry {
        binding,
        resource: buffer.as_entire_binding(),
    }
}

#[cfg(test)]
mod tests {
    use super::{planned_dispatches, PlannedDispatch, DISPATCH_SPP, MAX_GROUPS_X};

    /// `planned_workgroup` of shaders/render/entry.wgsl: workgroup `i` of a dispatch of `spp`
    /// dispatch samples as (entry of the list, slice).
    fn planned_workgroup(ids: &[u32], d: PlannedDispatch, spp: u32, i: u32) -> (u32, u32) {
        let zd = spp.div_ceil(DISPATCH_SPP).max(1);
        let full = d.full * zd;
        if i < full {
            (1 + i / zd, i % zd)
        } else if i - full < d.partial_count {
            let e = ids[(d.partial_first + i - full) as usize];
            (e & 0xffff, e >> 16)
        } else {
            (0, 0)
        }
    }

    /// Runs every dispatch of the list as `Renderer::submit` sizes it (rows of at most 65 535
    /// workgroups) and checks that each run's slices below its dispatch samples / 8 are taken
    /// once each, in the dispatch that covers them, and that no other workgroup names a run.
    fn check(most: &[u32], per: u32) {
        let mut runs: Vec<(u32, u32)> = most
            .iter()
            .enumerate()
            .map(|(i, &m)| (m, i as u32))
            .collect();
        runs.sort_by(|a, b| b.0.cmp(&a.0).then(a.1.cmp(&b.1)));
        let (ids, dispatches) = planned_dispatches(&runs, per).unwrap();
        assert_eq!(ids[0], u32::MAX);
        let spp = runs.first().map_or(0, |r| r.0);
        assert_eq!(dispatches.len() as u32, spp.div_ceil(per));
        let mut taken = vec![vec![0u32; (spp.div_ceil(DISPATCH_SPP)) as usize]; most.len()];
        for (k, &d) in dispatches.iter().enumerate() {
            let k = k as u32;
            let dspp = (spp - k * per).min(per);
            let zd = dspp.div_ceil(DISPATCH_SPP);
            let groups = d.workgroups;
            assert_eq!(groups, d.full * zd + d.partial_count);
            assert!(groups > 0, "dispatch {k} of {dispatches:?} is empty");
            let x = groups.min(MAX_GROUPS_X);
            for i in 0..x * groups.div_ceil(x) {
                let (entry, z) = planned_workgroup(&ids, d, dspp, i);
                if entry == 0 {
                    assert!(i >= groups, "workgroup {i} of {groups} names no run");
                    continue;
                }
                assert!(i < groups);
                assert!(z < zd);
                let run = ids[entry as usize] as usize;
                let slice = k * per / DISPATCH_SPP + z;
                assert!(
                    slice < most[run].div_ceil(DISPATCH_SPP),
                    "run {run} slice {slice}"
                );
                taken[run][slice as usize] += 1;
            }
        }
        for (run, &m) in most.iter().enumerate() {
            let want = m.div_ceil(DISPATCH_SPP) as usize;
            assert!(
                taken[run][..want].iter().all(|&t| t == 1),
                "run {run}: {:?}",
                &taken[run]
            );
            assert!(
                taken[run][want..].iter().all(|&t| t == 0),
                "run {run}: {:?}",
                &taken[run]
            );
        }
    }

    #[test]
    fn a_planned_pass_takes_every_runs_slices_once_and_launches_no_empty_workgroup() {
        let mut x = 12345u64;
        let mut next = |n: u64| {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((x >> 33) % n) as u32
        };
        for slices in [1u32, 2, 3, 16, 1024] {
            let per = DISPATCH_SPP * slices;
            for runs in [1usize, 7, 300] {
                // Ragged counts: most runs small, a few far larger, some at slice boundaries.
                let most: Vec<u32> = (0..runs)
                    .map(|_| match next(4) {
                        0 => 1 + next(16),
                        1 => per * (1 + next(3)),
                        2 => 1 + next(4 * per as u64),
                        _ => 8 * (1 + next(40)),
                    })
                    .collect();
                check(&most, per);
            }
            check(&[per; 5], per);
        }
        // More runs than a dispatch row holds (one slice: every run is a full one).
        check(&vec![24; 70_000], DISPATCH_SPP);
    }
}
