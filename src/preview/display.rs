//! The display pass (`shaders/preview/display.wgsl`): draws the running mean, tone mapped, into
//! the window's surface texture, or into an offscreen texture of the same format for a
//! screenshot of exactly what the window shows, statistics overlay included.

use super::overlay::{self, OverlayImage};
use crate::gpu::util::read_buffer;
use crate::gpu::GpuContext;
use crate::render::interactive::Sweep;
use crate::render::Renderer;
use anyhow::{bail, Result};
use bytemuck::{Pod, Zeroable};

/// The display pass's shader, `shaders/preview/display.wgsl`.
pub fn display_kernel() -> Result<crate::shader::Kernel> {
    crate::shader::Composition::new("preview/display.wgsl").compose()
}

/// Twin of `Display` in `shaders/preview/display.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
struct DisplayParams {
    image: [u32; 2],
    view: [u32; 2],
    inv_n: f32,
    scale: f32,
    split_row: u32,
    inv_n_above: f32,
    slices: u32,
    unfolded_scale: f32,
    overlay: [u32; 2],
    /// `Tonemap::index` of the curve (shaders/output/tonemap.wgsl).
    curve: u32,
    curve_pad: u32,
}

/// The display pipeline and what it reads of one renderer.
pub struct Display {
    format: wgpu::TextureFormat,
    pipeline: wgpu::RenderPipeline,
    params: wgpu::Buffer,
    /// The host's folded totals as f32 (uploaded after each fold).
    folded: Option<wgpu::Buffer>,
    bind_group: Option<wgpu::BindGroup>,
    /// The renderer's [`Renderer::generation`] (folds and restarts) when `folded` was uploaded.
    folded_generation: Option<u64>,
    /// The overlay's texture (group 1), the lines and scale it was rasterised from, its size.
    overlay_group: wgpu::BindGroup,
    overlay_key: Option<(Vec<String>, u32)>,
    overlay_size: (u32, u32),
}

impl Display {
    /// Builds the pipeline for targets of `format`.
    pub fn new(ctx: &GpuContext, format: wgpu::TextureFormat) -> Result<Self> {
        let kernel = display_kernel()?;
        let scope = ctx.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let module = ctx
            .device
            .create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some("preview display"),
                source: wgpu::ShaderSource::Naga(std::borrow::Cow::Owned(kernel.module)),
            });
        let pipeline = ctx
            .device
            .create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some("preview display"),
                layout: None,
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some("vs"),
                    compilation_options: Default::default(),
                    buffers: &[],
                },
                primitive: wgpu::PrimitiveState::default(),
                depth_stencil: None,
                multisample: wgpu::MultisampleState::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &module,
                    entry_point: Some("fs"),
                    compilation_options: Default::default(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format,
                        blend: None,
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            });
        if let Some(e) = pollster::block_on(scope.pop()) {
            bail!("the preview's display shader failed to build: {e}");
        }
        let params = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("display params"),
            size: std::mem::size_of::<DisplayParams>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let overlay_group = overlay_group(ctx, &pipeline, &OverlayImage::default());
        Ok(Display {
            format,
            pipeline,
            params,
            folded: None,
            bind_group: None,
            folded_generation: None,
            overlay_group,
            overlay_key: None,
            overlay_size: (0, 0),
        })
    }

    /// Shows `lines` as the overlay at `scale` from the next frame on (rasterised and uploaded
    /// only when they or the scale changed).
    pub fn set_overlay(&mut self, ctx: &GpuContext, lines: Vec<String>, scale: u32) {
        let key = Some((lines, scale));
        if self.overlay_key == key {
            return;
        }
        let (lines, scale) = key.clone().expect("just made");
        let image = overlay::rasterize(&lines, scale);
        self.overlay_group = overlay_group(ctx, &self.pipeline, &image);
        self.overlay_size = (image.width, image.height);
        self.overlay_key = key;
    }

    /// The overlay's size in target pixels, as the last [`Display::set_overlay`] made it.
    pub fn overlay_size(&self) -> (u32, u32) {
        self.overlay_size
    }

    /// Reads from `renderer` from now on (after it was made, or re-made at another size).
    pub fn bind(&mut self, ctx: &GpuContext, renderer: &Renderer) {
        let (w, h) = renderer.size();
        let folded = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("folded sums (display)"),
            size: (w as u64 * h as u64 * 16).max(16),
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        self.bind_group = Some(ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("preview display"),
            layout: &self.pipeline.get_bind_group_layout(0),
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: self.params.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: renderer.unfolded_sums().as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: folded.as_entire_binding(),
                },
            ],
        }));
        self.folded = Some(folded);
        self.folded_generation = None;
    }

    /// Uploads what changed since the last frame: the folded totals after a fold or restart, and
    /// the sizes, sample counts (`sweep`: the pass in progress) and exposure.
    pub fn update(
        &mut self,
        ctx: &GpuContext,
        renderer: &Renderer,
        view: (u32, u32),
        (exposure, tonemap): (f32, crate::output::Tonemap),
        sweep: Option<Sweep>,
        show_overlay: bool,
    ) {
        let totals = renderer.folded();
        if let Some(folded) = &self.folded {
            if self.folded_generation != Some(renderer.generation()) {
                let f32s: Vec<[f32; 4]> = totals.sum.iter().map(|s| s.map(|x| x as f32)).collect();
                ctx.queue
                    .write_buffer(folded, 0, bytemuck::cast_slice(&f32s));
                self.folded_generation = Some(renderer.generation());
            }
        }
        let (w, h) = renderer.size();
        let n = renderer.samples_done();
        let p = DisplayParams {
            image: [w, h],
            view: [view.0.max(1), view.1.max(1)],
            inv_n: if n == 0 { 0.0 } else { 1.0 / n as f32 },
            scale: exposure.exp2(),
            split_row: sweep.map_or(0, |s| s.next_row),
            inv_n_above: sweep.map_or(0.0, |s| 1.0 / (n + s.spp as u64) as f32),
            slices: renderer.unfolded_layout().slices,
            unfolded_scale: renderer.unfolded_layout().scale as f32,
            overlay: if show_overlay {
                [self.overlay_size.0, self.overlay_size.1]
            } else {
                [0, 0]
            },
            curve: tonemap.index(),
            curve_pad: 0,
        };
        ctx.queue
            .write_buffer(&self.params, 0, bytemuck::bytes_of(&p));
    }

    /// Records the display pass into `target` (a view of a texture of this display's format).
    pub fn draw(&self, enc: &mut wgpu::CommandEncoder, target: &wgpu::TextureView) {
        let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("preview display"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: target,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        if let Some(bg) = &self.bind_group {
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, bg, &[]);
            pass.set_bind_group(1, &self.overlay_group, &[]);
            pass.draw(0..3, 0..1);
        }
    }

    /// Draws a frame of `width`×`height` as the window shows it into an offscreen texture and
    /// returns it as 8-bit RGB rows (top first). Call [`Display::update`] with the same size first.
    pub fn capture(&self, ctx: &GpuContext, width: u32, height: u32) -> Result<Vec<u8>> {
        let bgra = match self.format {
            wgpu::TextureFormat::Bgra8Unorm | wgpu::TextureFormat::Bgra8UnormSrgb => true,
            wgpu::TextureFormat::Rgba8Unorm | wgpu::TextureFormat::Rgba8UnormSrgb => false,
            f => bail!("cannot capture the preview from a surface of format {f:?}"),
        };
        let texture = ctx.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("preview capture"),
            size: wgpu::Extent3d {
                width,
                height,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: self.format,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        // Rows of a texture copy are padded to 256 bytes.
        let row = (width * 4).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT)
            * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let buffer = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("preview capture"),
            size: row as u64 * height as u64,
            usage: wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut enc = ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("preview capture"),
            });
        self.draw(&mut enc, &texture.create_view(&Default::default()));
        enc.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &texture,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &buffer,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(row),
                    rows_per_image: Some(height),
                },
            },
            wgpu::Extent3d {
                width,
                height,
                depth_or_array_layers: 1,
            },
        );
        ctx.queue.submit([enc.finish()]);
        let bytes = read_buffer(ctx, &buffer, row as u64 * height as u64)?;
        let mut rgb = Vec::with_capacity(width as usize * height as usize * 3);
        for y in 0..height as usize {
            let line = &bytes[y * row as usize..][..width as usize * 4];
            for p in line.chunks_exact(4) {
                if bgra {
                    rgb.extend_from_slice(&[p[2], p[1], p[0]]);
                } else {
                    rgb.extend_from_slice(&p[..3]);
                }
            }
        }
        Ok(rgb)
    }
}

/// A texture of `image` (1×1 when it is empty) and its bind group for group 1 of `pipeline`.
fn overlay_group(
    ctx: &GpuContext,
    pipeline: &wgpu::RenderPipeline,
    image: &OverlayImage,
) -> wgpu::BindGroup {
    let (w, h, texels) = if image.width == 0 || image.height == 0 {
        (1, 1, &[overlay::BOX][..])
    } else {
        (image.width, image.height, &image.texels[..])
    };
    let size = wgpu::Extent3d {
        width: w,
        height: h,
        depth_or_array_layers: 1,
    };
    let texture = ctx.device.create_texture(&wgpu::TextureDescriptor {
        label: Some("preview overlay"),
        size,
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::R8Unorm,
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    ctx.queue.write_texture(
        wgpu::TexelCopyTextureInfo {
            texture: &texture,
            mip_level: 0,
            origin: wgpu::Origin3d::ZERO,
            aspect: wgpu::TextureAspect::All,
        },
        texels,
        wgpu::TexelCopyBufferLayout {
            offset: 0,
            bytes_per_row: Some(w),
            rows_per_image: Some(h),
        },
        size,
    );
    let view = texture.create_view(&Default::default());
    ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("preview overlay"),
        layout: &pipeline.get_bind_group_layout(1),
        entries: &[wgpu::BindGroupEntry {
            binding: 0,
            resource: wgpu::BindingResource::TextureView(&view),
        }],
    })
}

#[cfg(test)]
mod tests {
    #[test]
    fn display_shader_validates() {
        super::display_kernel().unwrap().validate().unwrap();
    }
}

#[cfg(test)]
mod layout_tests {
    use super::*;
    use std::mem::{offset_of, size_of};

    /// `DisplayParams` and the shader's `Display` must not drift: same members, same offsets.
    #[test]
    fn display_params_match_their_wgsl_twin() {
        let (members, span) = display_kernel()
            .unwrap()
            .struct_layout("Display")
            .expect("struct Display");
        let wgsl: Vec<(String, usize)> = members
            .iter()
            .map(|(n, o)| (n.clone(), *o as usize))
            .collect();
        let rust: Vec<(String, usize)> = [
            ("image", offset_of!(DisplayParams, image)),
            ("view", offset_of!(DisplayParams, view)),
            ("inv_n", offset_of!(DisplayParams, inv_n)),
            ("scale", offset_of!(DisplayParams, scale)),
            ("split_row", offset_of!(DisplayParams, split_row)),
            ("inv_n_above", offset_of!(DisplayParams, inv_n_above)),
            ("slices", offset_of!(DisplayParams, slices)),
            ("unfolded_scale", offset_of!(DisplayParams, unfolded_scale)),
            ("overlay", offset_of!(DisplayParams, overlay)),
            ("curve", offset_of!(DisplayParams, curve)),
            ("curve_pad", offset_of!(DisplayParams, curve_pad)),
        ]
        .iter()
        .map(|(n, o)| (n.to_string(), *o))
        .collect();
        assert_eq!(wgsl, rust);
        assert_eq!(span as usize, size_of::<DisplayParams>());
    }
}
