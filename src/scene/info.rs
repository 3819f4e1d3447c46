//! `pathlab info`: what a scene holds and how pathlab will render it.

use anyhow::Result;
use std::io::Write;
use std::path::Path;

/// Writes a line to stdout; a closed pipe (`pathlab info | head -3`) ends the listing quietly
/// rather than in a panic, as other command-line tools do.
macro_rules! say {
    ($out:expr, $($arg:tt)*) => {
        match writeln!($out, $($arg)*) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => return Ok(()),
            Err(e) => return Err(anyhow::Error::from(e).context("cannot write to stdout")),
        }
    };
}

/// `pathlab info`: triangles, materials, lights, cameras, bounds, BVH, features, kernel.
pub fn run(path: Option<&Path>, bsdf: Option<crate::bsdf::BsdfKind>) -> Result<()> {
    let mut scene = crate::cli::load_scene(path)?;
    let mut out = std::io::stdout().lock();
    if let Some(bsdf) = bsdf {
        scene.bsdf = bsdf;
    }
    let b = scene.bounds();
    say!(out, "scene:        {}", scene.name);
    say!(out, "triangles:    {}", scene.triangle_count());
    say!(out, "materials:    {}", scene.materials.len());
    say!(out, "textures:     {}", scene.textures.len());
    say!(
        out,
        "area lights:  {} emissive triangles, total power {:.4}",
        scene.area_lights.len(),
        scene.total_light_power()
    );
    say!(out, "punctual:     {} lights", scene.punctual_lights.len());
    say!(out, "cameras:      {}", scene.cameras.len());
    say!(
        out,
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
        say!(
            out,
            "origin:       [{}, {}, {}] (the scene is rebased there for f32 precision)",
            o.x,
            o.y,
            o.z
        );
    }
    // As the renderer splits it (render::PreparedScene, on the positions its kernels see).
    let clock = std::time::Instant::now();
    let (_, local) = crate::render::kernel_positions(&scene);
    let split = crate::render::bvh_split(
        &crate::render::kernel::KernelFeatures::of_scene(&scene),
        &local,
        true,
    );
    let split_seconds = clock.elapsed().as_secs_f64();
    let bvh = &split.bvh;
    let s = &bvh.stats;
    say!(
        out,
        "bvh:          {} binary nodes collapsed to {} 4-wide ones (traversal stack ≤ {} entries), {} leaves ({}..{} triangles, mean {:.2}), depth {}, SAH cost {:.3}, {:.1} bytes/triangle, built in {:.3} s",
        s.nodes, s.wide_nodes, crate::bvh::wide::stack_bound(&bvh.wide), s.leaves, s.min_leaf_size, s.max_leaf_size, s.avg_leaf_size, s.depth,
        s.sah_cost, s.bytes_per_triangle, s.build_seconds
    );
    if split.hoisted.is_empty() {
        say!(out, "hoisted:      none (the BVH holds every triangle)");
    } else {
        say!(
            out,
            "hoisted:      {} largest triangles tested ahead of the BVH, which holds the other {}: estimated cost per ray {:.2} against {:.2} for one tree over all (SAH units; the split and its trees built in {:.3} s)",
            split.hoisted.len(),
            s.triangles,
            split.cost_split,
            split.cost_whole,
            split_seconds
        );
    }
    let features = crate::scene::SceneFeatures::of(&scene);
    let names = features.names();
    say!(
        out,
        "features:     {}",
        if names.is_empty() {
            "none".to_string()
        } else {
            names.join(", ")
        }
    );
    say!(
        out,
        "bsdf:         {} ({})",
        scene.bsdf.name(),
        scene.bsdf.info().help
    );
    // The environment `render` gives the scene without options (a scene with no light gets the
    // default white one).
    let (env, _) = crate::cli::EnvArgs::default().environment(&scene)?;
    say!(
        out,
        "environment:  {}",
        env.as_ref().map_or("none".to_string(), |e| format!(
            "{} (the default for a scene without lights; --env none turns it off)",
            e.describe()
        ))
    );
    scene.environment = env;
    let kernel = crate::render::kernel::KernelFeatures::of_scene(&scene);
    let options = crate::render::kernel::KernelOptions {
        hoisted: split.hoisted.len() as u32,
        ..Default::default()
    };
    let mut composition =
        crate::render::kernel::composition(&kernel, &Default::default(), &options)
            .map_err(anyhow::Error::msg)?;
    if kernel.brute_force.is_some() {
        composition =
            crate::render::kernel::brute_force_source(composition, &scene.name, &scene.positions);
    }
    let composed = composition.compose()?;
    say!(
        out,
        "kernel:       {} ({} bytes of WGSL composed from {})",
        kernel.name(),
        composed.wgsl()?.len(),
        composed.label
    );
    for u in features.unsupported() {
        say!(out, "note:         {u}");
    }
    for w in &scene.warnings {
        say!(out, "warning:      {w}");
    }
    Ok(())
}
