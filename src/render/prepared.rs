//! The prepared scene: a loaded scene with its BVH, its feature set and its GPU buffers, built
//! once and shared by every renderer made for it (render, converge, figures, stress, preview and
//! the tests), so that nothing builds a BVH or uploads a buffer twice.

use super::radiance_scale;
use super::scene_data::{self, SceneData};
use crate::bvh::Bvh;
use crate::gpu::util::storage_buffer;
use crate::gpu::GpuContext;
use crate::scene::{Scene, SceneFeatures};
use anyhow::Result;
use glam::Vec3;

use super::kernel::BRUTE_FORCE_MAX_TRIANGLES;

/// The GPU buffers of a scene, as the render kernels bind them in group 0.
pub(crate) struct SceneBuffers {
    pub shade: wgpu::Buffer,
    pub materials: wgpu::Buffer,
    /// The light table (a zero buffer when the scene has none: the general kernel binds it).
    pub lights: wgpu::Buffer,
    pub bvh_nodes: wgpu::Buffer,
    pub bvh_triangles: wgpu::Buffer,
    pub bvh_triangle_tails: wgpu::Buffer,
    /// The environment map's texel table (shaders/light/environment.wgsl), when it has one.
    pub env_texels: Option<wgpu::Buffer>,
    /// The punctual lights' table (shaders/light/punctual.wgsl), when the scene has any.
    pub punctual: Option<wgpu::Buffer>,
    /// The metallic-roughness BSDF's albedo table (shaders/bsdf/albedo_table.wgsl; 8 KiB, bound
    /// only by kernels with that BSDF).
    pub albedo_table: wgpu::Buffer,
    /// Texture slots and texels (shaders/texture/sample.wgsl), when materials use textures.
    pub texture_slots: Option<wgpu::Buffer>,
    pub texels: Option<wgpu::Buffer>,
    /// Per-corner texture coordinates, colours and tangents (shaders/texture/attributes.wgsl),
    /// when the kernel reads them.
    pub tri_attributes: Option<wgpu::Buffer>,
}

/// A scene ready to render on one GPU context.
pub struct PreparedScene<'a> {
    pub ctx: &'a GpuContext,
    pub scene: Scene,
    /// The world point at the kernels' origin: they see every position (geometry, lights,
    /// cameras) minus this ([`render_origin`]); zero for a scene near the world's origin.
    pub shift: Vec3,
    /// The BVH of the positions the kernels see (world positions − `shift`), over the
    /// triangles not in `hoisted`.
    pub bvh: Bvh,
    /// The scene's largest triangles, which the BVH kernels test ahead of the BVH and the BVH
    /// leaves out (`bvh::hoist`; indices into the scene, ascending; empty for most scenes).
    pub hoisted: Vec<u32>,
    pub features: SceneFeatures,
    /// Emission is uploaded divided by this power of two (see [`radiance_scale`]).
    pub radiance_scale: f64,
    /// Emissive triangles in the light table.
    pub light_count: u32,
    /// Entries of the material buffer.
    pub material_count: u32,
    /// The module of the scene's constants (`scene_data::brute_force_wgsl`): for scenes the
    /// brute force traces, the triangles (moved to the render origin, as the buffers are), their
    /// shading records and the lights; for larger scenes with at most
    /// `kernel::MAX_CONST_LIGHTS` area lights, the lights alone (`CONST_LIGHTS`). Made once,
    /// composed into every renderer's kernel; `None` for scenes with neither.
    pub brute_source: Option<String>,
    /// Area lights that `brute_source` holds for light samples (`KernelOptions::const_lights`;
    /// 0: the kernels read the light table).
    pub const_lights: u32,
    /// How next-event estimation shares its samples among the environment map, the punctual
    /// lights and the area lights (by power, `light::light_choice`).
    pub light_choice: crate::light::LightChoice,
    /// Punctual lights in their table.
    pub punctual_count: u32,
    /// The uploaded map's size in texels (after any halving); (0, 0) without a map.
    pub env_size: (u32, u32),
    pub(crate) buffers: SceneBuffers,
}

impl<'a> PreparedScene<'a> {
    /// Builds the BVH and uploads the scene: shading data, materials (emission in the scaled
    /// units), the light table, the BVH, and for small scenes the brute-force triangles.
    ///
    /// The kernels see the scene translated by −[`PreparedScene::shift`] ([`render_origin`]):
    /// geometry, lights and cameras alike, so that a scene far from the world's origin renders
    /// with the precision it has near it; `scene` keeps its world coordinates.
    pub fn new(ctx: &'a GpuContext, scene: Scene) -> Result<Self> {
        Self::with_hoisting(ctx, scene, true)
    }

    /// [`PreparedScene::new`], with `hoist: false` a BVH over every triangle (for comparison:
    /// the hoisted triangles of `bvh::hoist` change rounding, not the estimate).
    pub fn with_hoisting(ctx: &'a GpuContext, mut scene: Scene, hoist: bool) -> Result<Self> {
        let (shift, local) = kernel_positions(&scene);
        let kernel_features = super::kernel::KernelFeatures::of_scene(&scene);
        let split = bvh_split(&kernel_features, &local, hoist);
        let (bvh, hoisted) = (split.bvh, split.hoisted);
        let mut data = SceneData::new(&scene, &local);
        let max_binding = ctx.limits.max_storage_buffer_binding_size;
        let textures = if kernel_features.textures {
            let t = crate::texture::GpuTextures::new(&scene, None, max_binding)?;
            for (m, slots) in data.materials.iter_mut().zip(&t.material_slots) {
                m.textures = *slots;
            }
            for w in &t.warnings {
                log::warn!("{}: {w}", scene.name);
                scene.warnings.push(w.clone());
            }
            Some(t)
        } else {
            None
        };
        let attributes = match kernel_features.attributes {
            Some(_) => Some(crate::texture::attributes::TriAttributes::new(
                &scene,
                max_binding,
            )?),
            None => None,
        };
        let radiance_scale = radiance_scale(&scene);
        for m in &mut data.materials {
            for c in 0..3 {
                m.emission[c] = (m.emission[c] as f64 / radiance_scale) as f32;
            }
        }
        let usage = wgpu::BufferUsages::empty();
        let (tri_verts, tri_tails) = bvh.gpu_triangles();
        let hoisted_source = (!hoisted.is_empty()).then(|| {
            let tris: Vec<[Vec3; 3]> = hoisted.iter().map(|&i| local[i as usize]).collect();
            scene_data::hoisted_wgsl(&tris, &hoisted)
        });
        let features = SceneFeatures::of(&scene);
        let radius = 0.5 * scene.bounds().extent().length().max(f32::MIN_POSITIVE);
        let env_table = scene.environment.as_ref().and_then(|env| {
            let max =
                crate::light::environment::max_texels(ctx.limits.max_storage_buffer_binding_size);
            env.gpu_table(max, radiance_scale, radius, &ctx.info.name)
        });
        let env_power = env_table.as_ref().and_then(|t| t.power);
        let env_texels = match &env_table {
            Some(t) => Some((
                storage_buffer(
                    ctx,
                    "environment map",
                    bytemuck::cast_slice(&t.texels),
                    usage,
                )?,
                t.width,
                t.height,
            )),
            None => None,
        };
        let env_size = env_texels.as_ref().map_or((0, 0), |e| (e.1, e.2));
        let punctual_local: Vec<_> = scene
            .punctual_lights
            .iter()
            .map(|l| crate::scene::PunctualLight {
                position: l.position - shift,
                ..l.clone()
            })
            .collect();
        let punctual = crate::light::punctual::gpu_lights(&punctual_local, radius, radiance_scale);
        let area_power = (!data.lights.is_empty()).then(|| scene.total_light_power() as f64);
        let punctual_power = (!punctual.is_empty()).then(|| {
            scene
                .punctual_lights
                .iter()
                .map(|l| crate::light::punctual::power(l, radius))
                .sum::<f64>()
        });
        let light_choice = crate::light::light_choice(area_power, env_power, punctual_power);
        let buffers = SceneBuffers {
            env_texels: env_texels.map(|e| e.0),
            punctual: if punctual.is_empty() {
                None
            } else {
                Some(storage_buffer(
                    ctx,
                    "punctual lights",
                    bytemuck::cast_slice(&punctual),
                    usage,
                )?)
            },
            texture_slots: match &textures {
                Some(t) => Some(storage_buffer(
                    ctx,
                    "texture slots",
                    bytemuck::cast_slice(&t.slots),
                    usage,
                )?),
                None => None,
            },
            texels: match &textures {
                Some(t) => Some(storage_buffer(
                    ctx,
                    "texels",
                    bytemuck::cast_slice(&t.texels),
                    usage,
                )?),
                None => None,
            },
            tri_attributes: match &attributes {
                Some(a) => Some(storage_buffer(
                    ctx,
                    "triangle attributes",
                    bytemuck::cast_slice(&a.words),
                    usage,
                )?),
                None => None,
            },
            albedo_table: storage_buffer(
                ctx,
                "BSDF albedo table",
                bytemuck::cast_slice(&crate::bsdf::albedo_table::TABLE.buffer_data()),
                usage,
            )?,
            shade: storage_buffer(
                ctx,
                "triangle shading data",
                bytemuck::cast_slice(&data.shade_tris),
                usage,
            )?,
            materials: storage_buffer(
                ctx,
                "materials",
                bytemuck::cast_slice(&data.materials),
                usage,
            )?,
            lights: storage_buffer(
                ctx,
                "area lights",
                bytemuck::cast_slice(&data.lights),
                usage,
            )?,
            bvh_nodes: storage_buffer(ctx, "BVH nodes", bvh.node_bytes(), usage)?,
            bvh_triangles: storage_buffer(
                ctx,
                "BVH triangles",
                bytemuck::cast_slice(&tri_verts),
                usage,
            )?,
            bvh_triangle_tails: storage_buffer(
                ctx,
                "BVH triangle tails",
                bytemuck::cast_slice(&tri_tails),
                usage,
            )?,
        };
        ctx.check()?;
        let small = scene.triangle_count() <= BRUTE_FORCE_MAX_TRIANGLES;
        let lights_in_constants = data.lights.len() <= super::kernel::MAX_CONST_LIGHTS as usize
            && scene.triangle_count() <= 1 << 24;
        Ok(PreparedScene {
            const_lights: if small || lights_in_constants {
                data.lights.len() as u32
            } else {
                0
            },
            ctx,
            light_count: data.lights.len() as u32,
            material_count: data.materials.len() as u32,
            brute_source: if small {
                Some(scene_data::brute_force_wgsl(
                    &local,
                    &data.shade_tris,
                    &data.lights,
                ))
            } else if lights_in_constants {
                // The lights alone, for the BVH kernels' light samples (CONST_LIGHTS). The
                // constants carry triangle indices as f32 values, exact below 2^24. And the
                // hoisted triangles' tests, where there are any.
                Some(
                    scene_data::brute_force_wgsl(&[], &data.shade_tris, &data.lights)
                        + hoisted_source.as_deref().unwrap_or(""),
                )
            } else {
                // Too many lights for constants: the hoisted triangles' tests alone.
                hoisted_source.map(|h| scene_data::brute_force_wgsl(&[], &[], &[]) + &h)
            },
            light_choice,
            punctual_count: punctual.len() as u32,
            env_size,
            scene,
            shift,
            bvh,
            hoisted,
            features,
            radiance_scale,
            buffers,
        })
    }
}

/// The world point that the kernels' coordinates are relative to: the centre of the scene's
/// bounding box rounded, per axis, to a multiple of the power of two g ≥ 4 × the box's largest
/// extent (0 when the centre is within g/2 of the world's origin: such a scene keeps its world
/// coordinates, bit for bit).
///
/// Why: `offset_ray` (shaders/render/common.wgsl) moves every spawned ray off its surface by
/// 3e-5 × max(|p|, scene size), as the rounding error of a hit point grows with |p|. In world
/// coordinates far from the origin that margin is large next to the scene: 0.06 at 2e3, which
/// lifted the shading point 12% of the way to the tiny light of tests/render.rs's stiff scene and
/// biased it +4.3% (10 σ). In these coordinates every |p| is at most g/2 + extent/2 ≤ 4.5 × the
/// scene's size, wherever it lies. A multiple of g (≥ each coordinate's ulp) subtracts
/// exactly from every coordinate at least half the shift (Sterbenz): the geometry is the scene's,
/// not a rounded copy.
pub fn render_origin(scene: &Scene) -> Vec3 {
    let b = scene.bounds();
    let extent = b.extent().max_element();
    if !(extent.is_finite() && extent > 0.0) {
        return Vec3::ZERO;
    }
    let g = (4.0 * extent).max(f32::MIN_POSITIVE).log2().ceil().exp2();
    let centre = 0.5 * (b.min + b.max);
    let shift = (centre / g).round() * g;
    if shift.is_finite() {
        shift
    } else {
        Vec3::ZERO
    }
}

/// The kernels' origin ([`render_origin`]) and the scene's triangles as the kernels see them.
pub fn kernel_positions(scene: &Scene) -> (Vec3, Vec<[Vec3; 3]>) {
    let shift = render_origin(scene);
    let local = scene
        .positions
        .iter()
        .map(|t| t.map(|p| p - shift))
        .collect();
    (shift, local)
}

/// The BVH over `local` (the kernels' positions) and the triangles hoisted ahead of it
/// ([`crate::bvh::hoist::split`]), as a [`PreparedScene`] of a scene with `features` builds
/// them: cut-out materials hoist nothing (their ray casts walk hits in order through the BVH),
/// nor do the scenes the brute force traces (which has no hoisted tests), nor any with
/// `hoist: false`.
pub fn bvh_split(
    features: &super::kernel::KernelFeatures,
    local: &[[Vec3; 3]],
    hoist: bool,
) -> crate::bvh::hoist::Split {
    crate::bvh::hoist::split(
        local,
        hoist && !features.alpha && features.brute_force.is_none(),
    )
}
