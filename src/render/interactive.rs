//! Driving a render one pass at a time, for the preview window: the caller chooses each pass's
//! size, moves the camera, restarts, and looks at the running sums without disturbing them.
//!
//! A pass (a [`Sweep`]) is one iteration of [`Renderer::render`]'s loop (same dispatches, same
//! folds), run as tiles of rows so that one piece of work stays within a frame even where a
//! single sample per pixel of the whole image does not (lavapipe). Tiles change when a pixel's
//! samples are taken, not which or in what order they are summed, so a preview whose passes are
//! whole dispatches of [`super::DISPATCH_SPP`] samples ends with `render`'s image, bit for bit.

use super::{camera_params, Renderer, MAX_PASS_SPP};
use crate::scene::Camera;
use crate::stats::PixelSums;
use anyhow::{bail, Result};

/// See [`Renderer::unfolded_layout`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UnfoldedLayout {
    pub slices: u32,
    pub scale: f64,
}

/// A pass of `spp` samples per pixel in progress: rows above `next_row` have them already.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Sweep {
    pub spp: u32,
    pub next_row: u32,
}

impl Renderer<'_> {
    /// Starts a pass of at most `spp` samples per pixel (1..=[`MAX_PASS_SPP`]), fewer where a
    /// fold or the planned `total` comes first; `None` once `total` is reached. `total` is the
    /// planned sample count that samplers placing a fixed number of samples need, as
    /// `render --spp` gives it. Run it with [`Renderer::run_tile`].
    pub fn begin_sweep(&mut self, spp: u32, total: Option<u64>) -> Option<Sweep> {
        self.base_params.total_spp = total.map_or(0, |n| n.min(u32::MAX as u64) as u32);
        let remaining = total.map_or(u64::MAX, |n| n.saturating_sub(self.samples_done));
        let room = self.fold_spp() - self.unfolded;
        let k = (spp.clamp(1, MAX_PASS_SPP) as u64).min(room).min(remaining);
        (k > 0).then_some(Sweep {
            spp: k as u32,
            next_row: 0,
        })
    }

    /// Runs the next `rows` rows (at least one) of `sweep` and waits for them. Returns whether
    /// the sweep is complete: then its samples count, and the sums are folded where due.
    pub fn run_tile(&mut self, sweep: &mut Sweep, rows: u32) -> Result<bool> {
        let height = self.base_params.height;
        if sweep.next_row >= height {
            bail!("internal: a finished sweep was run again");
        }
        let rows = rows.clamp(1, height - sweep.next_row);
        self.submit(sweep.spp, sweep.next_row, rows, false)?;
        self.ctx.wait()?;
        sweep.next_row += rows;
        if sweep.next_row < height {
            return Ok(false);
        }
        self.samples_done += sweep.spp as u64;
        self.unfolded += sweep.spp as u64;
        if self.fold_due() {
            self.fold()?;
        }
        Ok(true)
    }

    /// Drops every sample so far: the next pass starts the accumulation again from sample 0.
    pub fn restart(&mut self) -> Result<()> {
        let mut enc = self
            .ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("restart"),
            });
        for b in &self.accum {
            enc.clear_buffer(b, 0, None);
        }
        enc.clear_buffer(&self.counters, 0, None);
        self.ctx.queue.submit([enc.finish()]);
        self.totals = PixelSums::zeros(self.base_params.width, self.base_params.height);
        self.unfolded = 0;
        self.additions.fill(0);
        self.generation += 1;
        self.samples_done = 0;
        self.sample_begin = 0;
        self.rays = 0;
        self.dropped = 0;
        self.ctx.wait()
    }

    /// Looks through `camera` from now on and restarts the accumulation.
    pub fn set_camera(&mut self, camera: &Camera) -> Result<()> {
        let c = camera_params(
            camera,
            self.prepared.shift,
            self.base_params.width,
            self.base_params.height,
        );
        let p = &mut self.base_params;
        p.cam_pos = c.cam_pos;
        p.tan_half_fov = c.tan_half_fov;
        p.cam_forward = c.cam_forward;
        p.cam_right = c.cam_right;
        p.cam_up = c.cam_up;
        self.restart()
    }

    /// The image size.
    pub fn size(&self) -> (u32, u32) {
        (self.base_params.width, self.base_params.height)
    }

    /// The GPU's f32 sums of the samples not yet folded (rgb + luminance per pixel, in
    /// [`Renderer::unfolded_layout`]): what the display pass adds to [`Renderer::folded`].
    pub fn unfolded_sums(&self) -> &wgpu::Buffer {
        &self.accum[0]
    }

    /// How to read [`Renderer::unfolded_sums`]: `slices` copies of the image, one after another,
    /// each to be summed and multiplied by `scale` (the radiance scale emission was uploaded
    /// with) to give the unfolded samples' sum.
    pub fn unfolded_layout(&self) -> UnfoldedLayout {
        UnfoldedLayout {
            slices: self.slices,
            scale: self.radiance_scale,
        }
    }

    /// The host's f64 totals of everything folded so far (`n` samples per pixel).
    pub fn folded(&self) -> &PixelSums {
        &self.totals
    }

    /// All samples so far as f64 sums, without folding: the GPU's sums are read, not cleared,
    /// so the passes that follow add exactly what they would have added otherwise.
    pub fn peek_sums(&self) -> Result<PixelSums> {
        let mut all = self.totals.clone();
        if self.unfolded > 0 {
            self.add_gpu_sums(&mut all)?;
        }
        Ok(all)
    }
}
