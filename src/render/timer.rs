//! GPU seconds of a render, from timestamp queries.
//!
//! Wall-clock seconds include the host's share (submission, waiting, reading sums back) and, on
//! a CPU driver such as lavapipe, everything else the machine does meanwhile. Where the adapter
//! has `TIMESTAMP_QUERY`, every pass writes a timestamp at the start of its first dispatch and at
//! the end of its last; the difference, summed over passes, is the device's own time for the
//! samples. The parameter copies between a pass's dispatches fall inside that span, which is
//! what a pass costs on the device. Adapters without timestamps report `None`, never a guess.

use crate::gpu::util::read_pod;
use crate::gpu::GpuContext;
use anyhow::Result;

/// One pair of timestamps (start, end) resolved into a small buffer after each pass.
pub(crate) struct GpuTimer {
    query_set: wgpu::QuerySet,
    resolved: wgpu::Buffer,
    /// Nanoseconds per timestamp tick.
    period_ns: f64,
    /// Whether the last submitted pass wrote timestamps not yet read.
    pending: bool,
    /// Device seconds of every pass read so far.
    pub seconds: f64,
}

impl GpuTimer {
    /// `None` when the adapter has no timestamp queries.
    pub fn new(ctx: &GpuContext) -> Option<Self> {
        if !ctx.timestamps {
            return None;
        }
        let query_set = ctx.device.create_query_set(&wgpu::QuerySetDescriptor {
            label: Some("pass timestamps"),
            ty: wgpu::QueryType::Timestamp,
            count: 2,
        });
        let resolved = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("pass timestamps (resolved)"),
            size: 16,
            usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        Some(GpuTimer {
            query_set,
            resolved,
            period_ns: ctx.queue.get_timestamp_period() as f64,
            pending: false,
            seconds: 0.0,
        })
    }

    /// The timestamp writes for dispatch `i` of a pass of `n` dispatches: the start on the
    /// first, the end on the last.
    pub fn writes(&self, i: u64, n: u64) -> Option<wgpu::ComputePassTimestampWrites<'_>> {
        let first = i == 0;
        let last = i + 1 == n;
        (first || last).then_some(wgpu::ComputePassTimestampWrites {
            query_set: &self.query_set,
            beginning_of_pass_write_index: first.then_some(0),
            end_of_pass_write_index: last.then_some(1),
        })
    }

    /// Resolves the pass's two timestamps at the end of its encoder.
    pub fn resolve(&mut self, enc: &mut wgpu::CommandEncoder) {
        enc.resolve_query_set(&self.query_set, 0..2, &self.resolved, 0);
        self.pending = true;
    }

    /// Adds the last pass's span, once the queue has finished it. A span that runs backwards
    /// (a counter reset) is dropped rather than counted negative.
    pub fn collect(&mut self, ctx: &GpuContext) -> Result<()> {
        if !self.pending {
            return Ok(());
        }
        self.pending = false;
        let t: Vec<u64> = read_pod(ctx, &self.resolved, 2)?;
        if t[1] > t[0] {
            self.seconds += (t[1] - t[0]) as f64 * self.period_ns * 1e-9;
        }
        Ok(())
    }
}
