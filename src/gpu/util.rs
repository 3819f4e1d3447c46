//! Buffer upload and readback, and compute-pipeline creation with errors turned into `Result`s.

use super::GpuContext;
use anyhow::{anyhow, bail, Result};
use wgpu::util::DeviceExt;

const MIB: f64 = 1024.0 * 1024.0;

/// Creates a storage buffer holding `contents`, refusing with a clear message when it is larger
/// than the adapter allows for one storage binding. Empty contents get a 256-byte zero buffer, since
/// bindings may not be empty.
pub fn storage_buffer(
    ctx: &GpuContext,
    label: &str,
    contents: &[u8],
    extra_usage: wgpu::BufferUsages,
) -> Result<wgpu::Buffer> {
    let limit = ctx.limits.max_storage_buffer_binding_size;
    if contents.len() as u64 > limit {
        bail!(
            "{label} needs {:.1} MiB but {} allows at most {:.1} MiB in one storage binding; \
             pathlab does not split scene data across bindings, so this scene is too large for this adapter",
            contents.len() as f64 / MIB,
            ctx.info.name,
            limit as f64 / MIB
        );
    }
    let zero = [0u8; 256];
    let data = if contents.is_empty() {
        &zero[..]
    } else {
        contents
    };
    Ok(ctx
        .device
        .create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some(label),
            contents: data,
            usage: wgpu::BufferUsages::STORAGE | extra_usage,
        }))
}

/// Creates a zero-filled storage buffer of `size` bytes with the same size check.
pub fn storage_buffer_zeroed(
    ctx: &GpuContext,
    label: &str,
    size: u64,
    extra_usage: wgpu::BufferUsages,
) -> Result<wgpu::Buffer> {
    let limit = ctx.limits.max_storage_buffer_binding_size;
    if size > limit {
        bail!(
            "{label} needs {:.1} MiB but {} allows at most {:.1} MiB in one storage binding; \
             use a smaller image",
            size as f64 / MIB,
            ctx.info.name,
            limit as f64 / MIB
        );
    }
    Ok(ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: size.max(16),
        usage: wgpu::BufferUsages::STORAGE | extra_usage,
        mapped_at_creation: false,
    }))
}

/// Copies `size` bytes of `src` (which needs COPY_SRC) back to the host.
pub fn read_buffer(ctx: &GpuContext, src: &wgpu::Buffer, size: u64) -> Result<Vec<u8>> {
    let staging = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("readback"),
        size,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut enc = ctx
        .device
        .create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("readback"),
        });
    enc.copy_buffer_to_buffer(src, 0, &staging, 0, size);
    ctx.queue.submit([enc.finish()]);
    let (tx, rx) = std::sync::mpsc::channel();
    staging.map_async(wgpu::MapMode::Read, .., move |r| {
        let _ = tx.send(r);
    });
    ctx.wait()?;
    rx.recv()
        .map_err(|_| anyhow!("buffer mapping was dropped"))?
        .map_err(|e| anyhow!("cannot map a buffer for readback: {e}"))?;
    let data = staging
        .get_mapped_range(..)
        .map_err(|e| anyhow!("cannot read a mapped buffer: {e}"))?
        .to_vec();
    staging.unmap();
    Ok(data)
}

/// Reads back a buffer of plain values.
pub fn read_pod<T: bytemuck::Pod>(
    ctx: &GpuContext,
    src: &wgpu::Buffer,
    count: usize,
) -> Result<Vec<T>> {
    let bytes = read_buffer(ctx, src, (count * std::mem::size_of::<T>()) as u64)?;
    Ok(bytemuck::pod_collect_to_vec(&bytes))
}

/// Whether kernels keep wgpu's shader runtime checks (buffer bounds checks and loop bounding):
/// only when `PATHLAB_SHADER_CHECKS` is set to a value other than `0` (see `compute_pipeline`).
pub fn shader_checks() -> bool {
    env_flag("PATHLAB_SHADER_CHECKS")
}

/// Whether the environment variable `name` is set to a value other than empty or `0`.
pub fn env_flag(name: &str) -> bool {
    std::env::var_os(name).is_some_and(|v| v != "0" && !v.is_empty())
}

/// Builds a compute pipeline from a composed kernel (with the layout deduced from the shader),
/// and returns validation errors as an `Err` naming `label`.
pub fn compute_pipeline(
    ctx: &GpuContext,
    label: &str,
    kernel: &crate::shader::Kernel,
    entry: &str,
) -> Result<wgpu::ComputePipeline> {
    let scope = ctx.device.push_error_scope(wgpu::ErrorFilter::Validation);
    let desc = wgpu::ShaderModuleDescriptor {
        label: Some(label),
        source: wgpu::ShaderSource::Naga(std::borrow::Cow::Owned(kernel.module.clone())),
    };
    let module = if shader_checks() {
        ctx.device.create_shader_module(desc)
    } else {
        // SAFETY: pathlab's kernels are its own code, not user input. What the trusted module
        // drops is naga's own index clamping and loop bounding. Buffer accesses stay guarded by
        // the driver: wgpu enables Vulkan's robustBufferAccess wherever the device has it (every
        // conformant Vulkan device does, lavapipe included). The indices the kernels form come
        // from data the loader and the BVH builder validated (triangle, material, light, texture
        // and node indices are checked against their tables before upload), the one private
        // array indexed at run time (the traversal stack) is sized to the builder's depth bound
        // bvh::MAX_DEPTH, and every loop is bounded (by the max depth, that stack, or a table's
        // length). Measured on lavapipe in README "Where the time goes" (1.04× the samples
        // per second of the BVH kernel); `PATHLAB_SHADER_CHECKS=1` turns the checks back on,
        // and tests/commands.rs renders both ways and requires the same image.
        unsafe {
            ctx.device
                .create_shader_module_trusted(desc, wgpu::ShaderRuntimeChecks::unchecked())
        }
    };
    let pipeline = ctx
        .device
        .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some(label),
            layout: None,
            module: &module,
            entry_point: Some(entry),
            compilation_options: wgpu::PipelineCompilationOptions {
                constants: &[],
                zero_initialize_workgroup_memory: false,
            },
            cache: ctx.pipeline_cache.as_ref().map(|c| &c.cache),
        });
    if let Some(err) = pollster::block_on(scope.pop()) {
        bail!("kernel {label} failed to build: {err}");
    }
    ctx.check()?;
    if let Some(c) = &ctx.pipeline_cache {
        c.save();
    }
    Ok(pipeline)
}

/// Binds `buffers` (binding number, buffer) to group `group` of `pipeline`, runs one dispatch
/// of `workgroups` and waits for it: the harness of the small test and measurement kernels.
pub fn run_once(
    ctx: &GpuContext,
    pipeline: &wgpu::ComputePipeline,
    group: u32,
    buffers: &[(u32, &wgpu::Buffer)],
    workgroups: [u32; 3],
) -> Result<()> {
    let entries: Vec<wgpu::BindGroupEntry> = buffers
        .iter()
        .map(|&(binding, b)| wgpu::BindGroupEntry {
            binding,
            resource: b.as_entire_binding(),
        })
        .collect();
    let bind_group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: None,
        layout: &pipeline.get_bind_group_layout(group),
        entries: &entries,
    });
    let mut enc = ctx.device.create_command_encoder(&Default::default());
    {
        let mut pass = enc.begin_compute_pass(&Default::default());
        pass.set_pipeline(pipeline);
        pass.set_bind_group(group, &bind_group, &[]);
        pass.dispatch_workgroups(workgroups[0], workgroups[1], workgroups[2]);
    }
    ctx.queue.submit([enc.finish()]);
    ctx.wait()
}
