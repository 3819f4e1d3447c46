//! A device that can present to a window: the same adapter choice and device as the headless
//! context, restricted to adapters that support the window's surface.
//!
//! The instance stays the headless one (no display handle in its descriptor): on Vulkan, wgpu
//! enables every window-system extension the loader offers either way, so `render` and the
//! tests never need a display, and a window only adds a surface made from its own handles.

use super::context::{choose_adapter, instance, NO_VULKAN_HELP};
use super::GpuContext;
use anyhow::{bail, Context as _, Result};

/// A window's surface and the device that presents to it.
pub struct SurfaceContext<'window> {
    pub gpu: GpuContext,
    pub surface: wgpu::Surface<'window>,
}

impl<'window> SurfaceContext<'window> {
    /// Creates a surface for `target` (a window) and a device on an adapter that can present to
    /// it, chosen as [`GpuContext::new`] chooses among those.
    pub fn new(
        target: impl Into<wgpu::SurfaceTarget<'window>>,
        name: Option<&str>,
    ) -> Result<Self> {
        let inst = instance();
        let surface = inst
            .create_surface(target)
            .context("cannot create a Vulkan surface for the window")?;
        let adapters = pollster::block_on(inst.enumerate_adapters(wgpu::Backends::VULKAN));
        if adapters.is_empty() {
            bail!(NO_VULKAN_HELP);
        }
        let all: Vec<String> = adapters.iter().map(|a| a.get_info().name).collect();
        let usable: Vec<wgpu::Adapter> = adapters
            .into_iter()
            .filter(|a| a.is_surface_supported(&surface))
            .collect();
        if usable.is_empty() {
            bail!(
                "no Vulkan adapter can present to this window (adapters: {})",
                all.join(", ")
            );
        }
        let adapter = choose_adapter(usable, name)?;
        let gpu = GpuContext::on_adapter(adapter)?;
        Ok(SurfaceContext { gpu, surface })
    }

    /// The surface format to draw in: a plain (non-sRGB) 8-bit one, so that the display shader
    /// encodes sRGB itself exactly as the PNG writer does; else the first the surface offers.
    pub fn format(&self) -> Result<wgpu::TextureFormat> {
        let caps = self.surface.get_capabilities(&self.gpu.adapter);
        let plain = [
            wgpu::TextureFormat::Bgra8Unorm,
            wgpu::TextureFormat::Rgba8Unorm,
        ];
        caps.formats
            .iter()
            .copied()
            .find(|f| plain.contains(f))
            .or_else(|| caps.formats.first().copied())
            .context("the window's surface offers no texture format")
    }

    /// Configures (or re-configures after a resize) the surface at `width`×`height` (both > 0).
    pub fn configure(&self, format: wgpu::TextureFormat, width: u32, height: u32) -> Result<()> {
        let caps = self.surface.get_capabilities(&self.gpu.adapter);
        // FIFO is always available; it paces presentation without busy waiting.
        let present_mode = if caps.present_modes.contains(&wgpu::PresentMode::Mailbox) {
            wgpu::PresentMode::Mailbox
        } else {
            wgpu::PresentMode::Fifo
        };
        let config = wgpu::SurfaceConfiguration {
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
            format,
            color_space: wgpu::SurfaceColorSpace::Auto,
            width: width.max(1),
            height: height.max(1),
            desired_maximum_frame_latency: 2,
            present_mode,
            alpha_mode: caps
                .alpha_modes
                .first()
                .copied()
                .unwrap_or(wgpu::CompositeAlphaMode::Auto),
            view_formats: vec![],
        };
        self.surface.configure(&self.gpu.device, &config);
        self.gpu.check()
    }
}
