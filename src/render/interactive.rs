//! Driving a render one pass at a time, for the preview window: the caller chooses each pass's
//! size, moves the camera, restarts, and looks at the running sums without disturbing them.
//!
//! A pass here is exactly one iteration of [`Renderer::render`]'s loop (same dispatches, same
//! folds), so a preview that runs its passes in whole dispatches of [`super::DISPATCH_SPP`] samples
//! adds the same f32 values in the same order as `render`, and ends with the same image, bit for
//! bit.

use super::{camera_params, Renderer, FOLD_SPP, MAX_PASS_SPP};
use crate::gpu::util::read_pod;
use crate::scene::Camera;
use crate::stats::PixelSums;
use anyhow::Result;

impl Renderer<'_> {
    /// Runs one pass of at most `spp` samples per pixel (1..=[`MAX_PASS_SPP`]), fewer where a
    /// fold or the planned `total` comes first, and waits for it. Returns the samples per pixel
    /// it ran (0 once `total` is reached). `total` is the planned sample count that samplers
    /// placing a fixed number of samples need, as `render --spp` gives it.
    pub fn run_pass(&mut self, spp: u32, total: Option<u64>) -> Result<u32> {
        self.base_params.total_spp = total.map_or(0, |n| n.min(u32::MAX as u64) as u32);
        let remaining = total.map_or(u64::MAX, |n| n.saturating_sub(self.samples_done));
        let room = FOLD_SPP - self.unfolded;
        let k = (spp.clamp(1, MAX_PASS_SPP) as u64).min(room).min(remaining);
        if k == 0 {
            return Ok(0);
        }
        self.dispatch(k as u32)?;
        self.unfolded += k;
        if self.unfolded == FOLD_SPP {
            self.fold()?;
        }
        self.ctx.wait()?;
        Ok(k as u32)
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
        self.samples_done = 0;
        self.rays = 0;
        self.dropped = 0;
        self.ctx.wait()
    }

    /// Looks through `camera` from now on and restarts the accumulation.
    pub fn set_camera(&mut self, camera: &Camera) -> Result<()> {
        let c = camera_params(camera, self.base_params.width, self.base_params.height);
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

    /// The GPU's f32 sums of the samples not yet folded (rgb + luminance per pixel): what the
    /// display pass adds to [`Renderer::folded`].
    pub fn unfolded_sums(&self) -> &wgpu::Buffer {
        &self.accum[0]
    }

    /// The host's f64 totals of everything folded so far (`n` samples per pixel).
    pub fn folded(&self) -> &PixelSums {
        &self.totals
    }

    /// All samples so far as f64 sums, without folding: the GPU's sums are read, not cleared,
    /// so the passes that follow add exactly what they would have added otherwise.
    pub fn peek_sums(&self) -> Result<PixelSums> {
        let mut all = self.totals.clone();
        if self.unfolded == 0 {
            return Ok(all);
        }
        let n = all.sum.len();
        let s: Vec<[f32; 4]> = read_pod(self.ctx, &self.accum[0], n)?;
        let q: Vec<[f32; 4]> = read_pod(self.ctx, &self.accum[1], n)?;
        for (t, x) in all.sum.iter_mut().zip(&s) {
            for c in 0..4 {
                t[c] += x[c] as f64;
            }
        }
        for (t, x) in all.sum_sq.iter_mut().zip(&q) {
            for c in 0..4 {
                t[c] += x[c] as f64;
            }
        }
        all.n += self.unfolded;
        Ok(all)
    }
}

