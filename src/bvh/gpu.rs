//! GPU ray casting through `shaders/bvh/traverse.wgsl`: the driver that tests and measures the
//! GPU traversal against the CPU reference.

use super::{Bvh, Hit};
use crate::geometry::Ray;
use crate::gpu::{util, GpuContext};
use crate::shader::{Composition, Kernel};
use anyhow::{Context as _, Result};
use bytemuck::{Pod, Zeroable};
use std::time::Instant;

/// The ray-cast kernel: `shaders/bvh/raycast.wgsl` with the interface `pathlab::trace` bound to
/// the BVH traversal (`shaders/bvh/traverse.wgsl`: bindings 0, 1 and 10 of group 0, `Hit`,
/// `trace_closest`, `trace_any`), reading the records as 64-bit vectors when `int64`.
pub fn raycast_kernel(int64: bool) -> Result<Kernel> {
    raycast_composition(CastEntry::Range, int64).compose()
}

/// The ray-cast kernel's composition for `entry` (its shader defs; entry point `cast_main`),
/// with the 64-bit record loads when `int64` (the device must have `SHADER_INT64`).
pub fn raycast_composition(entry: CastEntry, int64: bool) -> Composition {
    let (closest, any, public) = match entry {
        CastEntry::Range => (true, true, false),
        CastEntry::Public => (true, true, true),
        CastEntry::ClosestOnly => (true, false, false),
        CastEntry::AnyOnly => (false, true, false),
    };
    let c = Composition::new("bvh/raycast.wgsl")
        .bind("pathlab::trace", "bvh/traverse.wgsl")
        .flag("CAST_CLOSEST", closest)
        .flag("CAST_ANY", any)
        .flag("CAST_PUBLIC", public)
        .flag("BVH_INT64", int64);
    // traverse.wgsl imports the scene's light constants where a renderer reads them (shader def
    // CONST_LIGHTS, never set here): an empty module.
    crate::render::kernel::with_brute_module(
        c,
        "no scene",
        crate::render::scene_data::brute_force_wgsl(&[], &[], &[]),
    )
}

/// The public-interface ray-cast kernel (`CastEntry::Public`) for a scene split by
/// `bvh::hoist`: `hoisted` (the hoisted triangles' positions with their scene indices, `ids`)
/// are tested in straight-line code ahead of the BVH (shader def HOISTED), as the render
/// kernels of such a scene do. With no hoisted triangles, the plain public kernel.
pub fn hoisted_raycast_composition(
    int64: bool,
    hoisted: &[[glam::Vec3; 3]],
    ids: &[u32],
) -> Composition {
    let c = raycast_composition(CastEntry::Public, int64);
    if hoisted.is_empty() {
        return c;
    }
    crate::render::kernel::with_brute_module(
        c.def("HOISTED", crate::shader::Def::UInt(hoisted.len() as u32)),
        "hoisted triangles",
        crate::render::scene_data::brute_force_wgsl(&[], &[], &[])
            + &crate::render::scene_data::hoisted_wgsl(hoisted, ids),
    )
}

/// Rays per dispatch: 16384 workgroups of 64, and 32 MiB of rays.
const CHUNK: usize = 1 << 20;

#[repr(C)]
#[derive(Pod, Zeroable, Clone, Copy)]
struct CastRay {
    origin: [f32; 3],
    t_min: f32,
    dir: [f32; 3],
    t_max: f32,
}

#[repr(C)]
#[derive(Pod, Zeroable, Clone, Copy)]
struct CastOut {
    t: f32,
    tri: u32,
    u: f32,
    v: f32,
    any_hit: u32,
}

/// Which kernel entry point casts the rays.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CastEntry {
    /// The internal `bvh_traverse` with each ray's `[t_min, t_max]` (and `t > 0`): the CPU
    /// reference's semantics whenever `t_min > 0`.
    Range,
    /// The public `trace_closest` / `trace_any`: `t` in `(0, t_max]`, `t_min` ignored.
    Public,
    /// Like `Range`, closest hit only (every any-hit answer is `false`).
    ClosestOnly,
    /// Like `Range`, any hit only (every closest hit is a miss).
    AnyOnly,
}

/// One cast result: the closest hit, and what the any-hit query said.
pub type CastResult = (Option<Hit>, bool);

/// A BVH uploaded to the GPU with the ray-cast pipeline built, for repeated casts.
pub struct RayCaster<'a> {
    ctx: &'a GpuContext,
    pipeline: wgpu::ComputePipeline,
    nodes: wgpu::Buffer,
    triangles: wgpu::Buffer,
    tails: wgpu::Buffer,
}

impl<'a> RayCaster<'a> {
    /// A caster with the record loads the device allows ([`GpuContext::int64`]).
    pub fn new(ctx: &'a GpuContext, bvh: &Bvh, entry: CastEntry) -> Result<Self> {
        Self::with_loads(ctx, bvh, entry, ctx.int64)
    }

    /// A caster with the 64-bit record loads when `int64` (which the device must have), else
    /// the 32-bit ones: both read the same buffers.
    pub fn with_loads(
        ctx: &'a GpuContext,
        bvh: &Bvh,
        entry: CastEntry,
        int64: bool,
    ) -> Result<Self> {
        let kernel = raycast_composition(entry, int64).compose()?;
        Self::from_kernel(ctx, bvh, &kernel, "cast_main")
    }

    /// A caster running entry point `entry` of `kernel`, a kernel with the ray-cast kernel's
    /// bindings (`shaders/bvh/raycast.wgsl`): for trying variants of the traversal.
    pub fn from_kernel(
        ctx: &'a GpuContext,
        bvh: &Bvh,
        kernel: &Kernel,
        entry: &str,
    ) -> Result<Self> {
        let pipeline = util::compute_pipeline(ctx, "bvh raycast", kernel, entry)?;
        let none = wgpu::BufferUsages::empty();
        let nodes = util::storage_buffer(ctx, "bvh nodes", bvh.node_bytes(), none)?;
        let (verts, tails) = bvh.gpu_triangles();
        let triangles =
            util::storage_buffer(ctx, "bvh triangles", bytemuck::cast_slice(&verts), none)?;
        let tails = util::storage_buffer(
            ctx,
            "bvh triangle tails",
            bytemuck::cast_slice(&tails),
            none,
        )?;
        Ok(RayCaster {
            ctx,
            pipeline,
            nodes,
            triangles,
            tails,
        })
    }

    /// Casts `rays`; results in ray order.
    pub fn cast(&self, rays: &[Ray]) -> Result<Vec<CastResult>> {
        Ok(self.cast_timed(rays)?.0)
    }

    /// Casts `rays` and also returns the seconds spent in the dispatches alone (submission to
    /// completion, without upload and readback). The first cast on a fresh pipeline includes the
    /// driver's shader compilation.
    pub fn cast_timed(&self, rays: &[Ray]) -> Result<(Vec<CastResult>, f64)> {
        let mut results = Vec::with_capacity(rays.len());
        let mut seconds = 0.0;
        for chunk in rays.chunks(CHUNK) {
            let (r, s) = self.cast_chunk(chunk)?;
            results.extend(r);
            seconds += s;
        }
        Ok((results, seconds))
    }

    fn cast_chunk(&self, rays: &[Ray]) -> Result<(Vec<CastResult>, f64)> {
        let ctx = self.ctx;
        let input: Vec<CastRay> = rays
            .iter()
            .map(|r| CastRay {
                origin: r.origin.to_array(),
                t_min: r.t_min,
                dir: r.dir.to_array(),
                t_max: r.t_max,
            })
            .collect();
        let ray_buf = util::storage_buffer(
            ctx,
            "bvh cast rays",
            bytemuck::cast_slice(&input),
            wgpu::BufferUsages::empty(),
        )?;
        let out_size = (rays.len() * std::mem::size_of::<CastOut>()) as u64;
        let out_buf = util::storage_buffer_zeroed(
            ctx,
            "bvh cast results",
            out_size,
            wgpu::BufferUsages::COPY_SRC,
        )?;
        let bind_group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("bvh raycast"),
            layout: &self.pipeline.get_bind_group_layout(0),
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: self.nodes.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: self.triangles.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: ray_buf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 3,
                    resource: out_buf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: super::BINDING_TRI_TAILS,
                    resource: self.tails.as_entire_binding(),
                },
            ],
        });
        ctx.check().context("binding the ray-cast buffers")?;

        let mut enc = ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("bvh raycast"),
            });
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("bvh raycast"),
                timestamp_writes: None,
            });
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &bind_group, &[]);
            pass.dispatch_workgroups(rays.len().div_ceil(64) as u32, 1, 1);
        }
        let clock = Instant::now();
        ctx.queue.submit([enc.finish()]);
        ctx.wait().context("casting rays through the BVH")?;
        let seconds = clock.elapsed().as_secs_f64();

        let out: Vec<CastOut> = util::read_pod(ctx, &out_buf, rays.len())?;
        let results = out
            .iter()
            .map(|o| {
                let hit = (o.tri != u32::MAX).then_some(Hit {
                    t: o.t,
                    triangle: o.tri,
                    u: o.u,
                    v: o.v,
                });
                (hit, o.any_hit != 0)
            })
            .collect();
        Ok((results, seconds))
    }
}

/// Casts `rays` through `bvh` on the GPU: for each ray its closest hit with `t` in
/// `[t_min, t_max]` and `t > 0`, and the any-hit answer for the same interval.
pub fn cast_rays(ctx: &GpuContext, bvh: &Bvh, rays: &[Ray]) -> Result<Vec<CastResult>> {
    RayCaster::new(ctx, bvh, CastEntry::Range)?.cast(rays)
}
