//! Kernel assembly: the render kernel is composed from WGSL fragments chosen by the scene's
//! features, so that code a scene does not need is never compiled (on lavapipe the JIT cost
//! grows much faster than the shader). Each fragment lives beside its concept under `shaders/`.

use crate::sampler::SamplerKind;
use bytemuck::{Pod, Zeroable};

/// Per-pass parameters: twin of `Params` in `shaders/render/common.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct Params {
    pub cam_pos: [f32; 3],
    pub tan_half_fov: f32,
    pub cam_forward: [f32; 3],
    pub aspect: f32,
    pub cam_right: [f32; 3],
    pub max_depth: u32,
    pub cam_up: [f32; 3],
    pub rr_depth: u32,
    pub width: u32,
    pub height: u32,
    pub spp: u32,
    pub sample_base: u32,
    pub seed: u32,
    pub light_count: u32,
    pub scene_scale: f32,
    pub total_spp: u32,
}

pub const COMMON: &str = include_str!("../../shaders/render/common.wgsl");
pub const SCENE: &str = include_str!("../../shaders/render/scene.wgsl");
pub const LIGHTS: &str = include_str!("../../shaders/render/lights.wgsl");
pub const LIGHTS_NONE: &str = include_str!("../../shaders/render/lights_none.wgsl");
pub const CAMERA: &str = include_str!("../../shaders/render/camera.wgsl");
pub const ACCUMULATE: &str = include_str!("../../shaders/render/accumulate.wgsl");
pub const PATH: &str = include_str!("../../shaders/render/path.wgsl");
pub const ENTRY: &str = include_str!("../../shaders/render/entry.wgsl");
pub const BVH_TRAVERSE: &str = include_str!("../../shaders/bvh/traverse.wgsl");
pub const BRUTE_FORCE: &str = include_str!("../../shaders/bvh/brute_force.wgsl");

/// Scenes with at most this many triangles are traced by brute force from a uniform buffer
/// (`shaders/bvh/brute_force.wgsl`); 48 bytes each must fit a 64 KiB uniform binding.
pub const BRUTE_FORCE_MAX_TRIANGLES: usize = 256;

/// What a kernel variant contains.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct KernelFeatures {
    /// The scene has emissive triangles: compile next-event estimation and bind the light table.
    pub area_lights: bool,
    /// The sample placement.
    pub sampler: SamplerKind,
    /// `Some(n)`: the scene's `n` triangles are tested by brute force (small scenes); `None`:
    /// BVH traversal.
    pub brute_force: Option<u32>,
}

impl KernelFeatures {
    /// Every feature on: the general kernel.
    pub const ALL: KernelFeatures = KernelFeatures {
        area_lights: true,
        sampler: SamplerKind::Independent,
        brute_force: None,
    };

    /// The smallest kernel for `scene` with the default options.
    pub fn of_scene(scene: &crate::scene::Scene) -> Self {
        KernelFeatures {
            area_lights: crate::scene::SceneFeatures::of(scene).area_lights,
            sampler: SamplerKind::default(),
            brute_force: (scene.triangle_count() <= BRUTE_FORCE_MAX_TRIANGLES)
                .then_some(scene.triangle_count() as u32),
        }
    }

    /// A short name for messages, e.g. `path+area_lights`.
    pub fn name(&self) -> String {
        let mut s = String::from("path");
        if self.area_lights {
            s.push_str("+area_lights");
        }
        s.push('+');
        s.push_str(self.sampler.name());
        match self.brute_force {
            Some(n) => s.push_str(&format!("+brute_force({n})")),
            None => s.push_str("+bvh"),
        }
        s
    }
}

/// The WGSL source of the path-tracing kernel for `features` (entry point `render`).
pub fn path_kernel_source(features: &KernelFeatures) -> String {
    let lights = if features.area_lights {
        LIGHTS
    } else {
        LIGHTS_NONE
    };
    let traversal = match features.brute_force {
        Some(n) => format!(
            "const BRUTE_TRIS: u32 = {n}u;\nconst BRUTE_VEC4S: u32 = {}u;\n{BRUTE_FORCE}",
            3 * n.max(1)
        ),
        None => BVH_TRAVERSE.to_string(),
    };
    [
        COMMON,
        features.sampler.wgsl(),
        &traversal,
        SCENE,
        lights,
        CAMERA,
        ACCUMULATE,
        PATH,
        ENTRY,
    ]
    .join("\n")
}
