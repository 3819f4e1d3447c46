//! Kernel assembly: the render kernel is composed from WGSL fragments chosen by the scene's
//! features, so that code a scene does not need is never compiled (on lavapipe the JIT cost
//! grows much faster than the shader). Each fragment lives beside its concept under `shaders/`.

use crate::integrator::{Estimator, Integrator};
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
    /// The scene's one rectangular light, for the light-rect and light-centre strategies (zero
    /// when the scene has none): a corner, its two edges, the emitting side's unit normal.
    pub rect_corner: [f32; 3],
    pub rect_area: f32,
    pub rect_edge_u: [f32; 3],
    /// 1 when the light emits from both faces.
    pub rect_two_sided: u32,
    pub rect_edge_v: [f32; 3],
    pub _rect_pad0: u32,
    pub rect_normal: [f32; 3],
    pub _rect_pad1: u32,
    pub rect_emission: [f32; 3],
    pub _rect_pad2: u32,
    pub row_offset: u32,
    /// Sample slices of the accumulators (see `render::MAX_SLICES`).
    pub slices: u32,
    pub _pad: [u32; 2],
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
pub const WARP: &str = crate::sampling::WARP_WGSL;
pub const INCIDENT: &str = include_str!("../../shaders/integrators/incident.wgsl");
pub const DIRECT: &str = include_str!("../../shaders/integrators/direct.wgsl");
pub const IRRADIANCE: &str = include_str!("../../shaders/integrators/irradiance.wgsl");

/// Scenes with at most this many triangles are traced by brute force from a uniform buffer
/// (`shaders/bvh/brute_force.wgsl`; 48 bytes each, within a 64 KiB uniform binding). Measured on
/// lavapipe (furnace sphere, 128², depth 4, M samples per CPU-second, brute force vs BVH):
/// 80 triangles 0.151 vs 0.030, 320: 0.037 vs 0.026, 1280: 0.010 vs 0.023.
pub const BRUTE_FORCE_MAX_TRIANGLES: usize = 512;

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

/// The ray-casting fragment for `features`: brute force over a uniform buffer, or BVH traversal.
fn traversal_source(features: &KernelFeatures) -> String {
    match features.brute_force {
        Some(n) => format!(
            "const BRUTE_TRIS: u32 = {n}u;\nconst BRUTE_VEC4S: u32 = {}u;\n{BRUTE_FORCE}",
            3 * n.max(1)
        ),
        None => BVH_TRAVERSE.to_string(),
    }
}

/// The WGSL source of the path-tracing kernel for `features` (entry point `render`).
pub fn path_kernel_source(features: &KernelFeatures) -> String {
    let lights = if features.area_lights {
        LIGHTS
    } else {
        LIGHTS_NONE
    };
    let traversal = traversal_source(features);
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

/// The WGSL source of the kernel for `features` estimating with `estimator` (entry point
/// `render`). The path tracer is exactly [`path_kernel_source`]; the direct-lighting and
/// irradiance integrators (shaders/integrators/) share the entry point and accumulator, and take
/// their strategy as the constant `STRATEGY`. They sample the light table, so they need
/// `features.area_lights`; the estimator must pass [`crate::integrator::validate`].
pub fn kernel_source(features: &KernelFeatures, estimator: &Estimator) -> Result<String, String> {
    crate::integrator::validate(estimator.integrator, estimator.strategy)?;
    let integrator = match estimator.integrator {
        Integrator::Path => return Ok(path_kernel_source(features)),
        Integrator::Direct => DIRECT,
        Integrator::Irradiance => IRRADIANCE,
    };
    if !features.area_lights {
        return Err(format!(
            "integrator '{}' estimates light arriving straight from emissive triangles, and the \
             scene has none",
            estimator.integrator
        ));
    }
    let traversal = traversal_source(features);
    let strategy = format!(
        "const STRATEGY: u32 = {}u; // {}",
        estimator.strategy.wgsl_id(),
        estimator.strategy
    );
    Ok([
        COMMON,
        features.sampler.wgsl(),
        &traversal,
        SCENE,
        LIGHTS,
        CAMERA,
        ACCUMULATE,
        WARP,
        &strategy,
        INCIDENT,
        integrator,
        ENTRY,
    ]
    .join("\n"))
}

/// Parses and validates WGSL with naga, as the tests do for every kernel variant (no GPU
/// needed); the error names `name` and points into the source.
pub fn validate_wgsl(name: &str, src: &str) -> Result<(), String> {
    let module = naga::front::wgsl::parse_str(src)
        .map_err(|e| format!("{name}: {}", e.emit_to_string(src)))?;
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::default(),
    )
    .validate(&module)
    .map_err(|e| format!("{name}: {}", e.emit_to_string(src)))?;
    Ok(())
}
