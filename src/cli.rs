//! Command-line pieces several commands share: the scene options and loading the scene. Each
//! command's options and body live with its module (`render::cli`, `render::bench`,
//! `scene::info`, `converge::cli`, `figures::cli`, `stress::cli`, `preview`); `main.rs` only
//! parses and dispatches.

use crate::integrator::{Estimator, Integrator, Strategy};
use crate::sampler::SamplerKind;
use crate::scene::{self, Camera, Scene};
use anyhow::Result;
use clap::Args;
use std::path::{Path, PathBuf};

#[derive(Args, Clone)]
pub struct SceneArgs {
    /// A .gltf or .glb file; the built-in Cornell box when omitted.
    pub scene: Option<PathBuf>,
    /// Which of the file's cameras to use (0-based); default: the first, else one that frames the scene.
    #[arg(long)]
    pub camera: Option<usize>,
    /// Vulkan adapter to use, by part of its name (also PATHLAB_ADAPTER).
    #[arg(long)]
    pub adapter: Option<String>,
}

/// The scene at `path`, or the built-in Cornell box.
pub fn load_scene(path: Option<&Path>) -> Result<Scene> {
    let scene = match path {
        Some(p) => scene::gltf::load(p)?,
        None => scene::builtin::cornell_box(),
    };
    Ok(scene)
}

/// How paths are traced, for `render` and `preview` alike (so that the preview's saved image is
/// `render`'s with the same options).
#[derive(Args, Clone)]
pub struct PathArgs {
    /// Path segments: 1 = emitters seen directly, 2 = direct lighting, 8 = up to 7 bounces.
    #[arg(long, default_value_t = 8)]
    pub max_depth: u32,
    #[arg(long, default_value_t = 0)]
    pub seed: u32,
    /// Turn Russian roulette off.
    #[arg(long)]
    pub no_rr: bool,
    /// Depth (segments, at least 1) from which Russian roulette may end paths.
    #[arg(long, default_value_t = 4)]
    pub rr_depth: u32,
}

impl PathArgs {
    /// Refuses values without a meaning.
    pub fn check(&self) -> Result<()> {
        if self.max_depth == 0 {
            anyhow::bail!("--max-depth must be at least 1 (1 = only emitters seen directly)");
        }
        if self.rr_depth == 0 && !self.no_rr {
            anyhow::bail!(
                "--rr-depth must be at least 1 (the first segment); to turn Russian roulette off \
                 use --no-rr"
            );
        }
        Ok(())
    }

    /// The Russian-roulette depth, `None` when it is off.
    pub fn roulette(&self) -> Option<u32> {
        (!self.no_rr).then_some(self.rr_depth)
    }
}

/// Which techniques estimate each pixel, from the registries: value lists and help come from
/// them (clap `ValueEnum`).
#[derive(Args, Clone)]
pub struct TechniqueArgs {
    /// Sample placement (the sampler registry, `src/sampler/mod.rs`).
    #[arg(long, value_enum, default_value_t = SamplerKind::default())]
    pub sampler: SamplerKind,
    /// What each pixel estimates (the integrator registry, `src/integrator/mod.rs`).
    #[arg(long, value_enum, default_value_t = Integrator::default())]
    pub integrator: Integrator,
    /// How direct/irradiance sample incident light (the strategy registry,
    /// `src/integrator/strategy/mod.rs`); the path tracer always uses mis-power.
    #[arg(long, value_enum, default_value_t = Strategy::default())]
    pub strategy: Strategy,
}

impl TechniqueArgs {
    /// The integrator with its strategy, refused when the combination makes no sense.
    pub fn estimator(&self) -> Result<Estimator> {
        Estimator::new(self.integrator, self.strategy).map_err(anyhow::Error::msg)
    }
}

/// The image's size, for `render` and `preview` (the window shows the image one to one).
#[derive(Args, Clone)]
pub struct SizeArgs {
    /// Image (and window) width in pixels.
    #[arg(long, default_value_t = 256)]
    pub width: u32,
    /// Default: the width divided by the camera's aspect ratio, else square.
    #[arg(long)]
    pub height: Option<u32>,
}

impl SizeArgs {
    /// (width, height), the height from `camera`'s aspect ratio when not given.
    pub fn resolve(&self, camera: &Camera) -> (u32, u32) {
        let height = self.height.unwrap_or_else(|| {
            let aspect = camera.aspect_ratio.unwrap_or(1.0);
            ((self.width as f32 / aspect).round() as u32).max(1)
        });
        (self.width, height)
    }
}
