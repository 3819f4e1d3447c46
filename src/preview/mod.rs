//! `pathlab preview`: a window that shows the progressive accumulator as it converges.
//!
//! The sampling is the `render` command's own [`crate::render::Renderer`], run one pass at a
//! time with passes sized from their measured time towards a frame budget, so the window stays
//! responsive even on lavapipe; the display pass (`shaders/preview/display.wgsl`) tone maps the
//! running mean into the window.
//!
//! The split: [`control`] (the state machine: camera, keys, restart/resize/pause, pass sizes,
//! title line) and [`overlay`] (the statistics drawn into the frame, rasterised with the 5×7
//! bitmap font of [`font`]) are windowless, compiled and unit-tested in every build; [`display`]
//! and [`window`] (wgpu surface and winit) exist only with the default-on `preview` cargo feature,
//! so a `--no-default-features` build has no window dependencies at all.

pub mod control;
#[cfg(feature = "preview")]
pub mod display;
pub mod font;
pub mod overlay;
#[cfg(feature = "preview")]
pub mod window;

use std::path::PathBuf;

/// The options of `pathlab preview`.
#[derive(clap::Args, Clone)]
pub struct PreviewArgs {
    #[command(flatten)]
    pub scene: crate::cli::SceneArgs,
    #[command(flatten)]
    pub size: crate::cli::SizeArgs,
    #[command(flatten)]
    pub path: crate::cli::PathArgs,
    /// The starting techniques (keys S, I and M cycle sampler, integrator and strategy).
    #[command(flatten)]
    pub technique: crate::cli::TechniqueArgs,
    /// Exposure in stops, for the window and the PNG.
    #[arg(long, default_value_t = 0.0)]
    pub exposure: f32,
    /// Tone mapping for the window and the PNG, as `render --tonemap`.
    #[arg(long, value_enum, default_value_t = crate::output::Tonemap::Neutral)]
    pub tonemap: crate::output::Tonemap,
    /// Stop sampling at this many samples per pixel; with --save or --screenshot, write them
    /// and close the window (the image is then `render`'s with the same options, bit for bit).
    #[arg(long)]
    pub spp: Option<u64>,
    /// Where key P (and a finished --spp run) saves: a .png path; the .exr is written beside it.
    /// Default: <scene name>-preview.png.
    #[arg(long)]
    pub save: Option<PathBuf>,
    /// With --spp: also write the window's last frame (what it displays) to this .png.
    #[arg(long)]
    pub screenshot: Option<PathBuf>,
    /// Time budget of one frame in milliseconds: each pass is sized to take about this long.
    #[arg(long, default_value_t = 33.0)]
    pub frame_ms: f64,
}

impl PreviewArgs {
    /// The PNG and EXR paths a save writes.
    pub fn save_paths(&self, scene_name: &str) -> [PathBuf; 2] {
        let png = self.save.clone().unwrap_or_else(|| {
            let stem = self
                .scene
                .scene
                .as_ref()
                .and_then(|p| p.file_stem())
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| scene_name.to_string());
            PathBuf::from(format!("{stem}-preview.png"))
        });
        let exr = png.with_extension("exr");
        [png.with_extension("png"), exr]
    }
}
