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
    #[command(flatten)]
    pub env: EnvArgs,
    /// Shade every surface with this BSDF. Default: glTF's metallic-roughness BSDF for glTF
    /// files (unless the file's asset.extras.pathlab.bsdf names another), Lambert for the
    /// built-in scenes; `lambert` renders any model as clay, with its base colours.
    #[arg(long, value_name = "BSDF")]
    pub bsdf: Option<crate::bsdf::BsdfKind>,
}

impl SceneArgs {
    /// Loads the scene (or the built-in Cornell box) and sets its environment and BSDF from
    /// the options.
    pub fn load(&self) -> Result<Scene> {
        let mut scene = load_scene(self.scene.as_deref())?;
        self.apply(&mut scene)?;
        Ok(scene)
    }

    /// Sets a loaded scene's environment and BSDF from the options.
    pub fn apply(&self, scene: &mut Scene) -> Result<()> {
        self.env.apply(scene)?;
        if let Some(bsdf) = self.bsdf {
            scene.bsdf = bsdf;
        }
        Ok(())
    }
}

/// The light from outside the scene.
#[derive(Args, Clone)]
pub struct EnvArgs {
    /// Environment light: an equirectangular .hdr or .exr image, or `none` (black). Default: none
    /// for scenes with lights; a uniform white environment (radiance 1) for a scene with no
    /// light at all, so that any model renders meaningfully.
    #[arg(long, value_name = "FILE|none")]
    pub env: Option<String>,
    /// A constant environment of this linear RGB radiance, e.g. `0.5,0.7,1` (or one number).
    #[arg(long, value_name = "R,G,B")]
    pub env_color: Option<String>,
    /// Multiplies the environment's radiance.
    #[arg(long, default_value_t = 1.0)]
    pub env_scale: f32,
    /// Turns the environment map about the up (+Y) axis, in degrees.
    #[arg(long, default_value_t = 0.0)]
    pub env_rotate: f32,
    /// Camera rays that leave the scene see black; the environment still lights the scene.
    #[arg(long)]
    pub no_env_background: bool,
}

/// Parses `R,G,B` or one number for all three: finite, not negative.
pub fn parse_color(s: &str, option: &str) -> Result<glam::Vec3> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    let values: Vec<f32> = parts
        .iter()
        .map(|p| p.parse::<f32>())
        .collect::<Result<_, _>>()
        .map_err(|_| {
            anyhow::anyhow!("{option} `{s}`: expected R,G,B (three numbers) or one number")
        })?;
    let c = match values[..] {
        [v] => glam::Vec3::splat(v),
        [r, g, b] => glam::Vec3::new(r, g, b),
        _ => anyhow::bail!("{option} `{s}`: expected R,G,B (three numbers) or one number"),
    };
    if !c.is_finite() || c.min_element() < 0.0 {
        anyhow::bail!("{option} `{s}`: each component must be finite and not negative");
    }
    Ok(c)
}

impl Default for EnvArgs {
    /// No option given: the command line's defaults.
    fn default() -> Self {
        EnvArgs {
            env: None,
            env_color: None,
            env_scale: 1.0,
            env_rotate: 0.0,
            no_env_background: false,
        }
    }
}

impl EnvArgs {
    /// Refuses values without a meaning (before anything is loaded).
    pub fn check(&self) -> Result<()> {
        if !(self.env_scale.is_finite() && self.env_scale >= 0.0) {
            anyhow::bail!(
                "--env-scale must be a finite number, not negative, not {}",
                self.env_scale
            );
        }
        if !self.env_rotate.is_finite() {
            anyhow::bail!(
                "--env-rotate must be a finite number of degrees, not {}",
                self.env_rotate
            );
        }
        if let (Some(e), Some(_)) = (&self.env, &self.env_color) {
            anyhow::bail!("--env {e} and --env-color: give one of them");
        }
        if let Some(c) = &self.env_color {
            parse_color(c, "--env-color")?;
        }
        Ok(())
    }

    /// The environment these options ask for on `scene`, and whether it is the default light of
    /// a scene without one.
    pub fn environment(&self, scene: &Scene) -> Result<(Option<crate::light::Environment>, bool)> {
        use crate::light::{EnvMap, EnvSource, Environment};
        self.check()?;
        let source = match (&self.env, &self.env_color) {
            (Some(e), _) if e.eq_ignore_ascii_case("none") => return Ok((None, false)),
            (Some(file), _) => EnvSource::Map(EnvMap::load(Path::new(file))?),
            (None, Some(c)) => EnvSource::Constant(parse_color(c, "--env-color")?),
            (None, None) if scene.area_lights.is_empty() && scene.punctual_lights.is_empty() => {
                let env = Environment {
                    scale: self.env_scale,
                    background: !self.no_env_background,
                    ..Environment::constant(glam::Vec3::ONE)
                };
                return Ok((Some(env), true));
            }
            (None, None) => return Ok((None, false)),
        };
        Ok((
            Some(Environment {
                source,
                scale: self.env_scale,
                rotate_degrees: self.env_rotate,
                background: !self.no_env_background,
            }),
            false,
        ))
    }

    /// Sets `scene`'s environment, saying so in one line when a scene without lights gets the
    /// default white one.
    pub fn apply(&self, scene: &mut Scene) -> Result<()> {
        let (env, default) = self.environment(scene)?;
        if default {
            eprintln!(
                "{}: the scene has no light; it is lit by a uniform white environment (radiance \
                 1). --env none renders it black, --env FILE or --env-color R,G,B lights it \
                 otherwise",
                scene.name
            );
        }
        scene.environment = env;
        Ok(())
    }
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
