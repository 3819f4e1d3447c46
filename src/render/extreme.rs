//! What renders at the extremes need: a radiance scale that keeps f32 samples and their squares
//! in range whatever the scene's emission, tiled rendering for images larger than one storage
//! binding, and a test hook that makes the kernel produce NaNs.

use super::kernel::KernelOptions;
use super::{camera_params, PreparedScene, RenderReport, RenderSettings, Renderer};
use crate::integrator::Estimator;
use crate::scene::{Camera, Scene};
use crate::stats::{PixelStats, PixelSums};
use anyhow::{bail, Result};
use glam::Vec3;

/// The power of two nearest the scene's largest emitted radiance component, the environment's
/// included (1 without emitters).
/// The renderer uploads emission divided by it and multiplies the sums back in f64, so that
/// samples of order one reach the f32 accumulators: emission 1e20 would square to 1e40 (f32
/// overflows past 3.4e38) and 1e-20 to 1e-40 (below f32's normal range; llvmpipe flushes
/// denormals to zero). A power of two makes the division and the multiplication exact.
pub fn radiance_scale(scene: &Scene) -> f64 {
    let max = scene
        .materials
        .iter()
        .flat_map(|m| m.emission.to_array())
        .filter(|e| e.is_finite() && *e > 0.0)
        .fold(0.0f32, f32::max)
        .max(
            scene
                .environment
                .as_ref()
                .map_or(0.0, |e| e.max_radiance())
                .min(f32::MAX),
        )
        .max(
            scene
                .punctual_lights
                .iter()
                .flat_map(|l| l.intensity.to_array())
                .filter(|e| e.is_finite())
                .fold(0.0f32, f32::max),
        );
    if max > 0.0 && max.is_finite() {
        2f64.powi((max as f64).log2().round() as i32)
    } else {
        1.0
    }
}

/// A rectangle of pixels of the full image.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TileRect {
    pub x: u32,
    pub y: u32,
    pub width: u32,
    pub height: u32,
}

/// Default largest tile: 2^20 pixels (16 MiB per GPU accumulator, 64 MiB of host f64 totals).
pub const DEFAULT_TILE_PIXELS: u64 = 1 << 20;

/// The tile size for a `width × height` image when a tile may hold at most `max_pixels`: rows of
/// whole workgroups (multiples of 8 pixels) where the image is wide enough.
pub fn tile_size(width: u32, height: u32, max_pixels: u64) -> (u32, u32) {
    let max_pixels = max_pixels.max(1);
    let tw = if (width as u64) <= max_pixels.isqrt() {
        width
    } else {
        let side = max_pixels.isqrt() as u32;
        if side >= 8 {
            side / 8 * 8
        } else {
            side.max(1)
        }
    };
    let th = (max_pixels / tw as u64).clamp(1, height as u64) as u32;
    (tw.min(width), th)
}

impl<'a> Renderer<'a> {
    /// [`Renderer::new`] whose kernel turns every sample with index ≡ 0 mod `every` into NaN
    /// (tests only): the samples must be dropped and counted in `dropped_samples`.
    pub fn with_injected_nans(
        prepared: &'a PreparedScene<'a>,
        camera: &Camera,
        settings: &RenderSettings,
        every: u32,
    ) -> Result<Self> {
        Self::injected(prepared, camera, settings, every, false)
    }

    /// [`Renderer::adaptive`] with [`Renderer::with_injected_nans`]'s kernel (tests only): the
    /// dropped samples then count which sample indices each pixel's planned passes took.
    pub fn adaptive_with_injected_nans(
        prepared: &'a PreparedScene<'a>,
        camera: &Camera,
        settings: &RenderSettings,
        every: u32,
    ) -> Result<Self> {
        Self::injected(prepared, camera, settings, every, true)
    }

    fn injected(
        prepared: &'a PreparedScene<'a>,
        camera: &Camera,
        settings: &RenderSettings,
        every: u32,
        adaptive: bool,
    ) -> Result<Self> {
        let options = KernelOptions {
            nan_every: every,
            adaptive,
            ..Default::default()
        };
        Self::build(prepared, camera, settings, Estimator::default(), options)
    }

    /// Points the renderer (built for at least `tile`'s size) at `tile` of a
    /// `full_width × full_height` image and clears everything accumulated. The camera model is
    /// unchanged: the pinhole's field of view is narrowed to the tile and its axis moved to the
    /// tile's centre, so that every pixel gets the rays it gets in the full image. The seed is
    /// mixed with the tile's index so that tiles do not repeat one another's samples.
    fn set_tile(
        &mut self,
        camera: &Camera,
        full_width: u32,
        full_height: u32,
        tile: TileRect,
        seed: u32,
    ) -> Result<()> {
        let (fw, fh) = (full_width as f32, full_height as f32);
        let (w, h) = (tile.width as f32, tile.height as f32);
        let full = camera_params(camera, self.prepared.shift, full_width, full_height);
        let tan = full.tan_half_fov;
        let aspect = full.aspect;
        let right = Vec3::from_array(full.cam_right);
        let up = Vec3::from_array(full.cam_up);
        let forward = Vec3::from_array(full.cam_forward)
            + right * (tan * aspect * (2.0 * tile.x as f32 + w - fw) / fw)
            + up * (tan * (fh - 2.0 * tile.y as f32 - h) / fh);
        let p = &mut self.base_params;
        p.width = tile.width;
        p.height = tile.height;
        p.aspect = w / h;
        p.tan_half_fov = tan * h / fh;
        p.cam_forward = forward.to_array();
        p.seed = seed;
        self.restart()
    }

    /// Renders a `settings.width × settings.height` image tile by tile, one after the other
    /// (with the pixel-major kernel layout when `spp` is under a workgroup's eight lanes),
    /// each with `spp` samples per pixel in its own accumulators of at most `max_tile_pixels`
    /// pixels (default [`DEFAULT_TILE_PIXELS`], and never more than one storage binding holds),
    /// and hands each finished tile's f64 sums to `on_tile`. Memory stays bounded by one tile
    /// whatever the image size. Returns the totals over all tiles (seconds, rays, dropped
    /// samples).
    pub fn render_tiled(
        prepared: &'a PreparedScene<'a>,
        camera: &Camera,
        settings: &RenderSettings,
        spp: u64,
        max_tile_pixels: Option<u64>,
        mut on_tile: impl FnMut(TileRect, &PixelSums) -> Result<()>,
    ) -> Result<RenderReport> {
        let ctx = prepared.ctx;
        let (width, height) = (settings.width, settings.height);
        if width == 0 || height == 0 {
            bail!("image size {width}×{height}: both sides must be at least 1 pixel");
        }
        let binding = ctx.limits.max_storage_buffer_binding_size / 16;
        let max = max_tile_pixels.unwrap_or(DEFAULT_TILE_PIXELS).min(binding);
        let (tw, th) = tile_size(width, height, max);
        let tile_settings = RenderSettings {
            width: tw,
            height: th,
            ..settings.clone()
        };
        let options = KernelOptions {
            pixel_major: spp < super::DISPATCH_SPP as u64,
            ..Default::default()
        };
        let mut r = Self::build(
            prepared,
            camera,
            &tile_settings,
            Estimator::default(),
            options,
        )?;
        let mut total = RenderReport {
            spp,
            seconds: 0.0,
            compile_seconds: r.compile_seconds,
            rays: 0,
            dropped_samples: 0,
            gpu_seconds: None,
        };
        let mut index = 0u32;
        for y in (0..height).step_by(th as usize) {
            for x in (0..width).step_by(tw as usize) {
                let tile = TileRect {
                    x,
                    y,
                    width: tw.min(width - x),
                    height: th.min(height - y),
                };
                let seed = settings.seed ^ index.wrapping_mul(0x9E37_79B9);
                r.set_tile(camera, width, height, tile, seed)?;
                let before = (r.rays, r.dropped);
                let rep = r.render_spp(spp)?;
                total.seconds += rep.seconds;
                total.rays += rep.rays - before.0;
                total.dropped_samples += rep.dropped_samples - before.1;
                on_tile(tile, &r.sums()?)?;
                index += 1;
            }
        }
        total.gpu_seconds = r.gpu_seconds();
        Ok(total)
    }

    /// [`Renderer::render_tiled`] stitched into one image: each finished tile's statistics are
    /// pasted into the full image's (see [`super::HOST_BYTES_PER_PIXEL_TILED`]). Returns the
    /// image, the totals and the number of tiles.
    pub fn render_tiled_stats(
        prepared: &'a PreparedScene<'a>,
        camera: &Camera,
        settings: &RenderSettings,
        spp: u64,
        max_tile_pixels: Option<u64>,
    ) -> Result<(PixelStats, RenderReport, u32)> {
        super::check_host_memory(settings.width, settings.height, true)?;
        let mut full = PixelStats::zeros(settings.width, settings.height, spp);
        let mut tiles = 0u32;
        let report = Self::render_tiled(
            prepared,
            camera,
            settings,
            spp,
            max_tile_pixels,
            |tile, sums| {
                full.paste(tile.x, tile.y, &sums.stats());
                tiles += 1;
                Ok(())
            },
        )?;
        Ok((full, report, tiles))
    }
}
