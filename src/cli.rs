//! Command-line pieces several commands share: the scene options and loading the scene. Each
//! command's options and body live with its module (`render::cli`, `render::bench`,
//! `scene::info`, `converge::cli`, `figures::cli`, `stress::cli`, `preview`); `main.rs` only
//! parses and dispatches.

use crate::scene::{self, Scene};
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
