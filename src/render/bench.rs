//! `pathlab bench`: samples/s, rays/s (counted on the GPU), WGSL size and first-dispatch
//! compile time of the scene's specialised kernel and of the general one, side by side. Without
//! a scene it measures the built-in Lambertian Cornell box and the same box with glTF materials
//! (GGX walls, metal and glossy blocks, textured floor) in one run, so the cost of materials is a
//! ratio taken on one machine at one time.

use super::{PreparedScene, RenderSettings, Renderer};
use crate::gpu::GpuContext;
use crate::timing::Stopwatch;
use anyhow::Result;
use clap::Args;

#[derive(Args, Clone)]
pub struct BenchArgs {
    #[command(flatten)]
    pub scene: crate::cli::SceneArgs,
    #[arg(long, default_value_t = 256)]
    pub width: u32,
    #[arg(long, default_value_t = 256)]
    pub height: u32,
    #[arg(long, default_value_t = 8)]
    pub max_depth: u32,
    /// Samples per pixel measured per kernel variant.
    #[arg(long, default_value_t = 64)]
    pub spp: u64,
    /// Use Russian roulette (the benchmark's yardstick runs without it).
    #[arg(long)]
    pub rr: bool,
    /// Measure the compile with an empty shader cache (a fresh temporary Mesa cache folder).
    #[arg(long)]
    pub cold_cache: bool,
}

/// `pathlab bench`: the scene's specialised kernel and the general one, side by side; without a
/// scene, the Lambertian Cornell box and the one with glTF materials.
pub fn run(args: BenchArgs) -> Result<()> {
    let first = args.scene.load()?;
    let mut scenes = vec![first];
    if args.scene.scene.is_none() {
        let mut m = crate::scene::builtin::cornell_box_materials();
        args.scene.apply(&mut m)?;
        scenes.push(m);
    }
    let ctx = GpuContext::new(args.scene.adapter.as_deref())?;
    for scene in scenes {
        bench_scene(&args, &ctx, scene)?;
    }
    Ok(())
}

fn bench_scene(args: &BenchArgs, ctx: &GpuContext, scene: crate::scene::Scene) -> Result<()> {
    let camera = scene.camera(args.scene.camera)?;
    let prepared = PreparedScene::new(ctx, scene)?;
    let scene = &prepared.scene;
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
            pacing: Default::default(),
            sampler: Default::default(),
        };
        let mut r = Renderer::new(&prepared, &camera, &settings)?;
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
