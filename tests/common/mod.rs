//! What the integration tests share: one GPU context per test binary, prepared scenes on it,
//! render helpers and temporary folders. Each test file that needs it says `mod common;`.
#![allow(dead_code)]

pub mod chi2;

use pathlab::gpu::GpuContext;
use pathlab::integrator::Estimator;
use pathlab::render::{PreparedScene, RenderSettings, Renderer};
use pathlab::scene::Scene;
use pathlab::stats::{PixelStats, PixelSums};
use std::path::PathBuf;
use std::sync::OnceLock;

/// The Vulkan adapter (lavapipe in CI), created once per test binary. A test that needs it
/// fails, never skips, when there is none.
pub fn ctx() -> &'static GpuContext {
    static CTX: OnceLock<GpuContext> = OnceLock::new();
    CTX.get_or_init(|| {
        GpuContext::new(None).expect(
            "these tests need a Vulkan adapter: install lavapipe (apt-get install -y mesa-vulkan-drivers)",
        )
    })
}

/// `scene` prepared on [`ctx`] (BVH built, buffers uploaded), kept for the whole test binary.
pub fn prepare(scene: Scene) -> &'static PreparedScene<'static> {
    let p = PreparedScene::new(ctx(), scene).expect("the scene uploads");
    Box::leak(Box::new(p))
}

/// Square settings without Russian roulette.
pub fn settings(size: u32, max_depth: u32, seed: u32) -> RenderSettings {
    RenderSettings {
        width: size,
        height: size,
        max_depth,
        seed,
        rr_depth: None,
        ..Default::default()
    }
}

/// Renders `spp` samples per pixel of `scene` with `estimator` and returns the f64 sums; panics
/// (naming the estimator) if the renderer refuses, and asserts that no sample was dropped.
pub fn render_sums(
    p: &'static PreparedScene<'static>,
    s: &RenderSettings,
    estimator: Estimator,
    spp: u64,
) -> PixelSums {
    let camera = p.scene.camera(None).unwrap();
    let mut r = Renderer::with_estimator(p, &camera, s, estimator)
        .unwrap_or_else(|e| panic!("{}: {e:#}", estimator.name()));
    let report = r.render_spp(spp).unwrap();
    assert_eq!(report.spp, spp);
    assert_eq!(
        report.dropped_samples,
        0,
        "{}: no sample may be NaN or Inf",
        estimator.name()
    );
    r.sums().unwrap()
}

/// [`render_sums`] as per-pixel statistics.
pub fn render(
    p: &'static PreparedScene<'static>,
    s: &RenderSettings,
    estimator: Estimator,
    spp: u64,
) -> PixelStats {
    render_sums(p, s, estimator, spp).stats()
}

/// A fresh temporary folder for one test, `pathlab-<name>-<pid>`, emptied if it exists.
pub fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("pathlab-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A path for a test's output folder, `pathlab-<name>-<pid>`, that does not exist yet (the
/// command under test must create it).
pub fn temp_path(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("pathlab-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// A folder that the tests of one file share, `pathlab-<group>-<pid>`, created if missing and
/// never cleared while the file's tests run.
pub fn shared_temp_dir(group: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("pathlab-{group}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The 20 × 20 diffuse plane (albedo 0.5, y = 0, front face +Y) of
/// `builtin::plane_under_rect_light` alone, its light's quad removed, with that scene's camera:
/// at height 0.5 looking straight down with a 90° field of view, so the image is the square
/// |x|, |z| ≤ 0.5 of the plane, mapped linearly. Nothing occludes the sky above it.
pub fn bare_plane() -> Scene {
    let setup = pathlab::scene::builtin::RectLightSetup::default();
    let mut s = pathlab::scene::builtin::plane_under_rect_light(&setup);
    s.positions.truncate(2);
    s.normals.truncate(2);
    s.texcoords.truncate(2);
    s.material_ids.truncate(2);
    s.collect_area_lights();
    s
}

/// The `pathlab` binary of this build, as a command.
pub fn pathlab() -> std::process::Command {
    std::process::Command::new(env!("CARGO_BIN_EXE_pathlab"))
}

/// Runs `pathlab ARGS` in `dir` and panics, with its output, unless it succeeds.
pub fn pathlab_ok(dir: &std::path::Path, args: &[&str]) -> std::process::Output {
    let out = pathlab().current_dir(dir).args(args).output().unwrap();
    assert_success(&out, &format!("pathlab {}", args.join(" ")));
    out
}

/// Panics, with `what` and the command's standard error, unless `out` is a success.
pub fn assert_success(out: &std::process::Output, what: &str) {
    assert!(
        out.status.success(),
        "{what} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Runs `pathlab ARGS` in `dir`, expects it to fail with a message and no panic, and returns
/// its standard error.
pub fn pathlab_err(dir: &std::path::Path, args: &[&str]) -> String {
    let out = pathlab().current_dir(dir).args(args).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(
        !out.status.success(),
        "pathlab {} succeeded",
        args.join(" ")
    );
    assert!(
        !err.contains("panicked"),
        "pathlab {} panicked: {err}",
        args.join(" ")
    );
    assert!(
        err.contains("error:"),
        "pathlab {}: no error message: {err}",
        args.join(" ")
    );
    err
}

/// The Cornell box (`scenes/cornell-box.gltf`, 32 triangles) with a sphere of
/// `2 · rings · segments` triangles in its white material floating in the middle: more than
/// 64 triangles, so the BVH traces it, and the box's walls and blocks are large next to the
/// sphere's triangles, so `bvh::hoist` tests them ahead of a BVH of the sphere.
pub fn cornell_with_sphere(rings: u32, segments: u32) -> Scene {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/cornell-box.gltf");
    let mut scene = pathlab::scene::gltf::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let white = scene.material_ids[0];
    let mut sphere = pathlab::bvh::synth::uv_sphere(rings, segments, |_| 0.8);
    sphere.transform(glam::Mat3::IDENTITY, glam::Vec3::new(2.78, 3.2, 2.6));
    for t in sphere.triangles() {
        scene.push_triangle(t, white);
    }
    scene
}
