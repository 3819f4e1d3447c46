//! The render kernel: composed (`crate::shader`) from the entry point
//! `shaders/render/entry.wgsl`, the integrator, strategy, sampler and ray caster chosen for the
//! render, and shader defs for the scene's features, so that code a scene does not need is never
//! compiled (on lavapipe the JIT cost grows much faster than the shader).

use crate::integrator::Estimator;
use crate::sampler::SamplerKind;
use crate::shader::{Composition, Def, Kernel};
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
    pub rect_pad_a: u32,
    pub rect_normal: [f32; 3],
    pub rect_pad_b: u32,
    pub rect_emission: [f32; 3],
    pub rect_pad_c: u32,
    pub row_offset: u32,
    /// Sample slices of the accumulators (see `render::MAX_SLICES`).
    pub slices: u32,
    /// The environment (shaders/light/environment.wgsl): map size, constant radiance, turn
    /// about +Y (radians), probability that next-event estimation picks it, camera sees it.
    pub env_width: u32,
    pub env_height: u32,
    pub env_radiance: [f32; 3],
    pub env_rotation: f32,
    pub env_light_prob: f32,
    pub env_background: u32,
    /// Punctual lights (shaders/light/punctual.wgsl) and the probability that next-event
    /// estimation picks them.
    pub punctual_count: u32,
    pub punctual_prob: f32,
    /// A planned (adaptive) dispatch's workgroup list (shaders/render/entry.wgsl
    /// `planned_workgroup`): the runs that take every slice of the dispatch, and where the
    /// dispatch's entries for runs that take fewer start in the list, and how many there are.
    pub plan_full: u32,
    pub plan_partial_first: u32,
    pub plan_partial_count: u32,
    pub plan_pad: u32,
}

/// Scenes with at most this many triangles are traced by brute force
/// (`shaders/bvh/brute_force.wgsl`), from triangles compiled into the kernel as constants; larger
/// ones by the BVH. Until the 4-wide BVH, scenes of 65 to 512 triangles took a brute-force loop
/// over a uniform buffer, which lost to the BVH everywhere but in a pathological furnace and was
/// then removed. Measured on lavapipe with the 4-wide BVH (M samples per CPU-second at 128², 64
/// spp, loop vs BVH): the Cornell box with a tessellated cube, depth 8: 80 triangles 0.244 vs
/// 0.454, 140: 0.144–0.147 vs 0.421–0.425, 224: 0.082–0.084 vs 0.421–0.425, 332: 0.058–0.065
/// vs 0.454–0.507, 464: 0.046 vs 0.532–0.535; the furnace sphere, depth 4, whose every triangle
/// is an emitter and every ray starts inside: 80 triangles 0.426–0.430 vs 0.351–0.355, 320:
/// 0.107–0.109 vs 0.299–0.304. (With the binary BVH an earlier stop measured 0.151 vs 0.030 at
/// 80, 0.037 vs 0.026 at 320.)
pub const BRUTE_FORCE_MAX_TRIANGLES: usize = super::scene_data::BRUTE_STRAIGHT_LINE_MAX;

/// What a kernel variant contains.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct KernelFeatures {
    /// The scene has emissive triangles: compile next-event estimation and bind the light table.
    pub area_lights: bool,
    /// The sample placement.
    pub sampler: SamplerKind,
    /// `Some(n)`: the scene's `n` triangles (at most [`BRUTE_FORCE_MAX_TRIANGLES`]) are tested
    /// by brute force; `None`: BVH traversal.
    pub brute_force: Option<u32>,
    /// What lights the scene from outside (shader defs ENV and ENV_MAP).
    pub env: EnvFeature,
    /// `KHR_lights_punctual` lights (shader def PUNCTUAL).
    pub punctual: bool,
    /// The BSDF bound to `pathlab::bsdf` (the metallic-roughness one also binds its albedo
    /// table).
    pub bsdf: crate::bsdf::BsdfKind,
    /// Materials sample textures (shader def TEXTURES; bindings 7 and 8).
    pub textures: bool,
    /// The per-corner surface attributes the kernel reads (shader def SURFACE_ATTRIBUTES,
    /// binding 9): texture coordinates, COLOR_0 and tangents as far as the scene has them.
    pub attributes: Option<crate::texture::attributes::TriAttributeLayout>,
    /// MASK or BLEND materials: the ray casters test alpha at every candidate hit (ALPHA).
    pub alpha: bool,
}

/// The environment a kernel compiles.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum EnvFeature {
    /// No environment: paths that leave the scene end in black.
    #[default]
    None,
    /// One radiance from every direction.
    Constant,
    /// An equirectangular map, importance-sampled.
    Map,
}

impl EnvFeature {
    pub fn of(env: Option<&crate::light::Environment>) -> Self {
        match env {
            None => EnvFeature::None,
            Some(e) if e.map().is_some() => EnvFeature::Map,
            Some(_) => EnvFeature::Constant,
        }
    }
}

impl KernelFeatures {
    /// Every feature on: the general kernel. The lights a scene brings from outside its
    /// triangles (environment, punctual lights) stay off: they need their own buffers and
    /// change how light samples are shared, so a kernel has them only when its scene does.
    pub const ALL: KernelFeatures = KernelFeatures {
        area_lights: true,
        sampler: SamplerKind::Independent,
        brute_force: None,
        env: EnvFeature::None,
        punctual: false,
        bsdf: crate::bsdf::BsdfKind::Lambert,
        textures: false,
        attributes: None,
        alpha: false,
    };

    /// The smallest kernel for `scene` with the default options.
    pub fn of_scene(scene: &crate::scene::Scene) -> Self {
        let f = crate::scene::SceneFeatures::of(scene);
        KernelFeatures {
            area_lights: f.area_lights,
            sampler: SamplerKind::default(),
            brute_force: (scene.triangle_count() <= BRUTE_FORCE_MAX_TRIANGLES)
                .then_some(scene.triangle_count() as u32),
            env: EnvFeature::of(scene.environment.as_ref()),
            punctual: !scene.punctual_lights.is_empty(),
            bsdf: scene.bsdf,
            textures: f.textures,
            attributes: (f.textures || !scene.colors.is_empty())
                .then(|| crate::texture::attributes::TriAttributeLayout::of(scene)),
            alpha: f.alpha,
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
        match self.env {
            EnvFeature::None => {}
            EnvFeature::Constant => s.push_str("+env"),
            EnvFeature::Map => s.push_str("+env_map"),
        }
        if self.punctual {
            s.push_str("+punctual");
        }
        if self.bsdf != crate::bsdf::BsdfKind::Lambert {
            s.push('+');
            s.push_str(self.bsdf.name());
        }
        if self.textures {
            s.push_str("+textures");
        }
        if let Some(a) = self.attributes {
            if a.color {
                s.push_str("+vertex_colors");
            }
        }
        if self.alpha {
            s.push_str("+alpha");
        }
        s
    }
}

/// Kernel options that are not scene features: each is a shader def of
/// `shaders/render/entry.wgsl`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct KernelOptions {
    /// Count rays on the GPU (for `bench`).
    pub count_rays: bool,
    /// Tests only: every sample whose index is a multiple of this (> 0) is made NaN.
    pub nan_every: u32,
    /// One pixel per invocation, one sample per slice (passes under 8 spp).
    pub pixel_major: bool,
    /// Each pixel takes its own samples of a pass from a plan (adaptive sampling, binding 4
    /// of group 1; src/render/adaptive.rs).
    pub adaptive: bool,
    /// Each invocation takes its pixel's 8 samples of a slice segment by segment, starting the
    /// next path as soon as one ends (shader def REFILL; the integrator must offer `segments`,
    /// and the paths must fit llvmpipe's loop bound: [`refill_fits`]).
    pub refill: bool,
    /// The BVH traversal reads its records, and the kernel the shading records, as 64-bit
    /// vectors (shader def BVH_INT64; the device must have `SHADER_INT64`:
    /// [`crate::gpu::GpuContext::int64`]). No effect on brute force.
    pub int64: bool,
    /// `n > 0`: the refill layout copies the scene's `n` materials into private memory once per
    /// invocation and reads them there (shader def PRIVATE_MATERIALS; `n` must be the material
    /// buffer's length). 0, and outside the refill layout: every hit reads the storage buffer.
    pub private_materials: u32,
    /// `n > 0`: light samples read the scene's `n` area lights from its constants module (shader
    /// def CONST_LIGHTS; `n` must be the light table's length, at most [`MAX_CONST_LIGHTS`], and
    /// the module the scene's: `PreparedScene::brute_source`), whatever casts the rays. 0: the
    /// light table and the ShadeTri buffer.
    pub const_lights: u32,
    /// `n > 0`: the scene's BVH leaves out its `n` largest triangles, which the ray casts test
    /// first in straight-line code (shader def HOISTED, `bvh::hoist`; the scene's constants
    /// module must have them: `PreparedScene::brute_source`). BVH kernels only.
    pub hoisted: u32,
}

/// Scenes with at most this many area lights read them from constants
/// ([`KernelOptions::const_lights`]): a light sample then selects among the lights' records
/// instead of loading them, which costs per light, but less than the loads even with many:
/// `pathlab bench --spp 64` on the Cornell box with its light cut into 8 and 32 triangles ran at
/// 1.12× and 1.08× the samples per second of the buffer reads (5.65/5.76 vs 5.06/5.09 and
/// 3.64/3.66 vs 3.39/3.39 M samples/s) with the brute force on constants; the BVH kernels
/// gained 1.04–1.07× (README "A wide BVH").
pub const MAX_CONST_LIGHTS: u32 = super::scene_data::BRUTE_STRAIGHT_LINE_MAX as u32;

/// Scenes with at most this many materials get them in private memory in the refill layout
/// ([`KernelOptions::private_materials`]): the Cornell box (4 materials) 1.15× the samples per
/// second (README "Where the time goes").
pub const MAX_PRIVATE_MATERIALS: u32 = 8;

/// llvmpipe ends a shader invocation's loops after this many iterations, counted over all its
/// loops together, and silently (README, "Conventions and limits").
pub const LOOP_ITERATION_BOUND: u64 = 65_535;

/// Loop iterations one ray cast through the BVH is allowed in [`refill_fits`]: node steps plus
/// leaf-triangle tests, as an 8-lane vector runs them. Measured with a temporary counter in
/// the traversal and path loops (128², 32 spp, depth 8, no Russian roulette; README "Where the
/// time goes"), per invocation of 8 paths: the dense benchmark scene (327,680 triangles) at
/// most 3,461 iterations on one lane and 19,040 summed over a vector's 8 lanes (a bound on the
/// vector's count); MetalRoughSpheresNoTextures (1,040,409) 1,779 and 7,839. At depth 8 this
/// constant allows 24,576.
pub const BVH_RAY_ITERATIONS: u64 = 160;

/// Loop iterations of one path segment besides its two ray casts (sampler and light-choice
/// loops), a generous allowance.
const SEGMENT_ITERATIONS: u64 = 64;

/// Whether 8 paths of at most `max_depth` segments in one invocation (the REFILL layout) stay
/// within half of [`LOOP_ITERATION_BOUND`], counting each segment's extension and shadow rays
/// at their worst: none for the straight-line brute force, [`BVH_RAY_ITERATIONS`] for the BVH.
/// Scenes with cut-out (MASK/BLEND) materials, whose ray casts may pass over up to 64 layers of
/// hits each, never refill.
/// Otherwise the kernel traces one path per invocation, whose iterations are an eighth of these.
pub fn refill_fits(features: &KernelFeatures, max_depth: u32) -> bool {
    let per_ray = match features.brute_force {
        Some(_) => 1,
        None => BVH_RAY_ITERATIONS,
    };
    let per_segment = SEGMENT_ITERATIONS + 2 * per_ray;
    !features.alpha
        && crate::shader::LANES as u64 * max_depth as u64 * per_segment <= LOOP_ITERATION_BOUND / 2
}

/// The root of every render kernel.
pub const ENTRY: &str = "render/entry.wgsl";

/// What the render kernel for `features` estimating with `estimator` is made of: the entry
/// point with the integrator, the strategy (direct and irradiance), the sampler and the ray
/// caster bound, and the shader defs of the features and options. Refuses an estimator the
/// features cannot serve.
pub fn composition(
    features: &KernelFeatures,
    estimator: &Estimator,
    options: &KernelOptions,
) -> Result<Composition, String> {
    crate::integrator::validate(estimator.integrator, estimator.strategy)?;
    if let Some(n) = features
        .brute_force
        .filter(|&n| n as usize > BRUTE_FORCE_MAX_TRIANGLES)
    {
        return Err(format!(
            "a brute-force kernel for {n} triangles: at most {BRUTE_FORCE_MAX_TRIANGLES} (larger \
             scenes take the BVH)"
        ));
    }
    let integrator = estimator.integrator.info();
    if integrator.needs_area_lights && !features.area_lights {
        return Err(format!(
            "integrator '{}' estimates light arriving straight from emissive triangles, and the \
             scene has none",
            estimator.integrator
        ));
    }
    if features.punctual && !integrator.all_lights {
        return Err(format!(
            "integrator '{}' does not include punctual lights (KHR_lights_punctual); use the \
             path integrator",
            estimator.integrator
        ));
    }
    if features.env != EnvFeature::None && !integrator.all_lights {
        return Err(format!(
            "integrator '{}' does not include light from the environment; use the path \
             integrator, or --env none",
            estimator.integrator
        ));
    }
    if (features.textures || features.attributes.is_some() || features.alpha)
        && !integrator.any_bsdf
    {
        return Err(format!(
            "integrator '{}' shades untextured, opaque surfaces only; use the path integrator",
            estimator.integrator
        ));
    }
    if features.bsdf != crate::bsdf::BsdfKind::Lambert && !integrator.any_bsdf {
        return Err(format!(
            "integrator '{}' shades Lambertian surfaces only, and the scene uses the {} BSDF; use \
             the path integrator, or --bsdf lambert",
            estimator.integrator,
            features.bsdf.name()
        ));
    }
    if options.refill && (!integrator.segments || options.pixel_major) {
        return Err(format!(
            "internal: the refill layout needs an integrator that offers its path's segments \
             (integrator '{}') and whole dispatches of 8 samples",
            estimator.integrator
        ));
    }
    if options.adaptive && options.pixel_major {
        return Err(
            "internal: adaptive passes list runs of 8 pixels with slices of 8 samples, \
                    which the pixel-major layout does not have"
                .to_string(),
        );
    }
    let mut c = Composition::new(ENTRY)
        .bind("pathlab::integrator", integrator.wgsl)
        .bind("pathlab::bsdf", features.bsdf.wgsl())
        .bind("pathlab::sampler", features.sampler.wgsl())
        .flag("AREA_LIGHTS", features.area_lights)
        .flag("COUNT_RAYS", options.count_rays)
        .flag("PIXEL_MAJOR", options.pixel_major)
        .flag("REFILL", options.refill)
        .flag("ADAPTIVE", options.adaptive)
        .flag("ENV", features.env != EnvFeature::None)
        .flag("ENV_MAP", features.env == EnvFeature::Map)
        .flag("PUNCTUAL", features.punctual)
        .flag(
            "LIGHT_CHOICE",
            features.env == EnvFeature::Map || features.punctual,
        )
        .flag("TEXTURES", features.textures)
        .flag("SURFACE_ATTRIBUTES", features.attributes.is_some())
        .flag("ALPHA", features.alpha)
        .flag("BVH_INT64", options.int64 && features.brute_force.is_none());
    if let Some(layout) = features.attributes {
        c = layout.apply(c);
    }
    if integrator.fixed_strategy.is_none() {
        c = c.bind("pathlab::strategy", estimator.strategy.info().wgsl);
    }
    if options.refill && options.private_materials > 0 {
        c = c.def("PRIVATE_MATERIALS", Def::UInt(options.private_materials));
    }
    if options.const_lights > 0 && features.area_lights {
        c = c.def("CONST_LIGHTS", Def::UInt(options.const_lights));
    }
    if options.hoisted > 0 && features.brute_force.is_none() {
        if features.alpha {
            return Err(
                "internal: hoisted triangles with cut-out materials (a scene with MASK or \
                        BLEND materials hoists none)"
                    .into(),
            );
        }
        c = c.def("HOISTED", Def::UInt(options.hoisted));
    }
    if options.nan_every > 0 {
        c = c.def("NAN_EVERY", Def::UInt(options.nan_every));
    }
    c = match features.brute_force {
        // The triangles' constants are zeros here (nothing is hit): a renderer provides its
        // scene's (`brute_force_source`).
        Some(n) => brute_force_source(
            c.bind("pathlab::trace", "bvh/brute_force.wgsl")
                .def("BRUTE_TRIS", Def::UInt(n)),
            "no scene",
            &vec![[glam::Vec3::ZERO; 3]; n as usize],
        ),
        // The lights' constants are empty here and the hoisted triangles zeros: a renderer
        // provides its scene's.
        None => with_brute_module(
            c.bind("pathlab::trace", "bvh/traverse.wgsl"),
            "no scene",
            super::scene_data::brute_force_wgsl(&[], &[], &[])
                + &super::scene_data::hoisted_wgsl(
                    &vec![[glam::Vec3::ZERO; 3]; options.hoisted as usize],
                    &(0..options.hoisted).collect::<Vec<_>>(),
                ),
        ),
    };
    Ok(c)
}

/// `composition` with the module of the brute-force triangles' constants made from `positions`
/// (the scene's `label`): see `render::scene_data::brute_force_wgsl`.
pub fn brute_force_source(
    composition: Composition,
    label: &str,
    positions: &[[glam::Vec3; 3]],
) -> Composition {
    with_brute_module(
        composition,
        label,
        super::scene_data::brute_force_wgsl(positions, &[], &[]),
    )
}

/// `composition` with `module`, a module made by `render::scene_data::brute_force_wgsl` for
/// the scene `label`.
pub fn with_brute_module(composition: Composition, label: &str, module: String) -> Composition {
    composition.source(
        super::scene_data::BRUTE_DATA,
        &format!("scene constants of {label}"),
        module,
    )
}

/// The composed render kernel (entry point `render`); see [`composition`].
pub fn kernel(
    features: &KernelFeatures,
    estimator: &Estimator,
    options: &KernelOptions,
) -> anyhow::Result<Kernel> {
    composition(features, estimator, options)
        .map_err(anyhow::Error::msg)?
        .compose()
}
