//! Headless wgpu device on Vulkan: adapter choice, device creation and error reporting.
//!
//! A hardware GPU is preferred; lavapipe (Mesa's CPU Vulkan driver) is the fallback. The user can
//! pick an adapter by (case-insensitive) substring of its name with `--adapter NAME` or the
//! `PATHLAB_ADAPTER` environment variable.

use anyhow::{anyhow, bail, Context as _, Result};
use std::sync::{Arc, Mutex};

/// Environment variable that picks an adapter by name, like `--adapter`.
pub const ADAPTER_ENV: &str = "PATHLAB_ADAPTER";

pub(crate) const NO_VULKAN_HELP: &str = "no Vulkan adapter found. pathlab needs a Vulkan driver: on \
Debian/Ubuntu install Mesa's software driver lavapipe with `apt-get install -y mesa-vulkan-drivers` \
(or your GPU vendor's Vulkan driver)";

/// One adapter as `pathlab adapters` lists it.
#[derive(Clone, Debug)]
pub struct AdapterSummary {
    pub name: String,
    pub backend: String,
    pub device_type: String,
    pub driver: String,
}

impl std::fmt::Display for AdapterSummary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} (backend {}, type {}, driver {})",
            self.name, self.backend, self.device_type, self.driver
        )
    }
}

fn summarize(info: &wgpu::AdapterInfo) -> AdapterSummary {
    AdapterSummary {
        name: info.name.clone(),
        backend: format!("{:?}", info.backend),
        device_type: format!("{:?}", info.device_type),
        driver: format!("{} {}", info.driver, info.driver_info)
            .trim()
            .to_string(),
    }
}

pub(crate) fn instance() -> wgpu::Instance {
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
    desc.backends = wgpu::Backends::VULKAN;
    wgpu::Instance::new(desc)
}

/// Lists every Vulkan adapter.
pub fn list_adapters() -> Vec<AdapterSummary> {
    let inst = instance();
    pollster::block_on(inst.enumerate_adapters(wgpu::Backends::VULKAN))
        .iter()
        .map(|a| summarize(&a.get_info()))
        .collect()
}

/// Rank for automatic choice: hardware first, then the rest, CPU drivers last.
fn preference(t: wgpu::DeviceType) -> u32 {
    match t {
        wgpu::DeviceType::DiscreteGpu => 0,
        wgpu::DeviceType::IntegratedGpu => 1,
        wgpu::DeviceType::VirtualGpu => 2,
        wgpu::DeviceType::Other => 3,
        wgpu::DeviceType::Cpu => 4,
    }
}

/// Picks from `adapters` (not empty) the one named by `name` (substring, case-insensitive), else
/// by `PATHLAB_ADAPTER`, else the most capable one.
pub(crate) fn choose_adapter(
    adapters: Vec<wgpu::Adapter>,
    name: Option<&str>,
) -> Result<wgpu::Adapter> {
    let wanted = name
        .map(str::to_string)
        .or_else(|| std::env::var(ADAPTER_ENV).ok().filter(|s| !s.is_empty()));
    let adapter = match &wanted {
        Some(w) => {
            let lw = w.to_lowercase();
            let found = adapters
                .iter()
                .position(|a| a.get_info().name.to_lowercase().contains(&lw));
            match found {
                Some(i) => adapters.into_iter().nth(i).unwrap(),
                None => {
                    let names: Vec<String> = adapters.iter().map(|a| a.get_info().name).collect();
                    bail!("no adapter matches {w:?}; available: {}", names.join(", "));
                }
            }
        }
        None => adapters
            .into_iter()
            .min_by_key(|a| preference(a.get_info().device_type))
            .unwrap(),
    };
    Ok(adapter)
}

/// A device and queue with what the kernels need to know about them.
pub struct GpuContext {
    pub adapter: wgpu::Adapter,
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub info: AdapterSummary,
    pub limits: wgpu::Limits,
    /// Whether timestamp queries are available (GPU timings in `bench`/`converge`).
    pub timestamps: bool,
    /// Whether kernels may use 64-bit integers (the device has `SHADER_INT64`, and
    /// `PATHLAB_NO_INT64` is not set): the BVH traversal then fetches its records in fewer,
    /// wider loads (`shaders/bvh/traverse.wgsl`, shader def BVH_INT64).
    pub int64: bool,
    /// wgpu's pipeline cache, where the adapter supports one.
    pub pipeline_cache: Option<super::cache::PipelineCacheFile>,
    /// Errors wgpu reported outside an error scope, and device loss; checked by [`GpuContext::check`].
    errors: Arc<Mutex<Vec<String>>>,
}

impl GpuContext {
    /// Creates a device on the adapter chosen by `name` (substring, case-insensitive), else by
    /// `PATHLAB_ADAPTER`, else the most capable one.
    pub fn new(name: Option<&str>) -> Result<Self> {
        let inst = instance();
        let adapters = pollster::block_on(inst.enumerate_adapters(wgpu::Backends::VULKAN));
        if adapters.is_empty() {
            bail!(NO_VULKAN_HELP);
        }
        let adapter = choose_adapter(adapters, name)?;
        Self::on_adapter(adapter)
    }

    pub(crate) fn on_adapter(adapter: wgpu::Adapter) -> Result<Self> {
        let info = summarize(&adapter.get_info());
        let supported = adapter.features();
        let mut wanted = wgpu::Features::TIMESTAMP_QUERY | wgpu::Features::PIPELINE_CACHE;
        let no_int64 = super::util::env_flag("PATHLAB_NO_INT64");
        if !no_int64 {
            wanted |= wgpu::Features::SHADER_INT64;
        }
        let features = supported & wanted;
        let alimits = adapter.limits();
        let limits = wgpu::Limits {
            max_storage_buffer_binding_size: alimits.max_storage_buffer_binding_size,
            max_buffer_size: alimits.max_buffer_size,
            max_storage_buffers_per_shader_stage: alimits.max_storage_buffers_per_shader_stage,
            max_compute_workgroup_size_x: alimits.max_compute_workgroup_size_x,
            max_compute_invocations_per_workgroup: alimits.max_compute_invocations_per_workgroup,
            max_compute_workgroups_per_dimension: alimits.max_compute_workgroups_per_dimension,
            ..wgpu::Limits::default()
        };
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("pathlab"),
            required_features: features,
            required_limits: limits.clone(),
            experimental_features: wgpu::ExperimentalFeatures::disabled(),
            memory_hints: wgpu::MemoryHints::Performance,
            trace: wgpu::Trace::Off,
        }))
        .with_context(|| format!("cannot create a device on {info}"))?;

        let errors = Arc::new(Mutex::new(Vec::new()));
        {
            let errors = errors.clone();
            device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
                errors.lock().unwrap().push(e.to_string());
            }));
        }
        {
            let errors = errors.clone();
            // A destroyed device is reported too: pathlab never destroys its own device while
            // it renders, so whoever did (a driver reset, a test) ended the render.
            device.set_device_lost_callback(move |reason, msg| {
                errors
                    .lock()
                    .unwrap()
                    .push(format!("the GPU device was lost ({reason:?}): {msg}"));
            });
        }
        let pipeline_cache = super::cache::PipelineCacheFile::open(&device, &adapter.get_info());
        Ok(GpuContext {
            pipeline_cache,
            adapter,
            device,
            queue,
            info,
            limits,
            timestamps: features.contains(wgpu::Features::TIMESTAMP_QUERY),
            int64: features.contains(wgpu::Features::SHADER_INT64),
            errors,
        })
    }

    /// Returns the first error wgpu reported since the last check (validation, out of memory,
    /// device loss), so callers turn it into a clean failure instead of a hang or garbage.
    pub fn check(&self) -> Result<()> {
        let mut errs = self.errors.lock().unwrap();
        if errs.is_empty() {
            return Ok(());
        }
        let all = errs.join("\n");
        errs.clear();
        Err(anyhow!("GPU error on {}: {all}", self.info.name))
    }

    /// Blocks until all submitted work has finished, then reports any error.
    pub fn wait(&self) -> Result<()> {
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| anyhow!("waiting for the GPU failed on {}: {e}", self.info.name))?;
        self.check()
    }

    /// Whether this is a CPU driver (lavapipe).
    pub fn is_cpu(&self) -> bool {
        self.info.device_type == "Cpu"
    }
}
