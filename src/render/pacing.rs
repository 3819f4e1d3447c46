//! Submissions sized from their measured time, so that no single submission can hold a GPU long
//! enough to trip the driver's watchdog (Windows' TDR after 2 s) or freeze a Linux desktop.
//!
//! A pass of `k` samples per pixel is `d` dispatches over the image's `h` rows. The unit of work
//! is one dispatch over one row; a submission is a number of whole dispatches over a tile of
//! rows. The [`Pacer`] measures each submission (host wall time from submit to completion, which
//! on a GPU is the device's time plus a small fixed cost) and sizes the next one to take about
//! [`FILL`] of the target, growing at most [`GROWTH`]× per step. It starts small (about
//! [`FIRST_SAMPLES`] samples), so the very first submission of a heavy scene is short.
//!
//! Splitting a pass this way changes neither the samples nor their order of summation: every
//! pixel's samples are added dispatch by dispatch as before (tiles of rows touch disjoint
//! pixels), and the folds into the host's f64 totals fall at the same sample counts. A paced
//! render is bit for bit the unpaced one (tests/pacing.rs).
//!
//! GPUs get [`GPU_TARGET`]; CPU drivers (lavapipe) are left unpaced by default: there is no
//! display to freeze, and each wait between submissions would cost throughput.

use std::time::Duration;

/// Default time per submission on a GPU.
pub const GPU_TARGET: Duration = Duration::from_millis(100);

/// The next submission aims at this fraction of the target.
pub const FILL: f64 = 0.6;

/// A submission is at most this many times the work of the last measured one.
pub const GROWTH: f64 = 4.0;

/// The first submission of a paced render takes about this many samples (a few milliseconds
/// on a GPU even with long paths; it grows [`GROWTH`]× per step from there).
pub const FIRST_SAMPLES: u64 = 1 << 16;

/// How a render sizes its submissions.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Pacing {
    /// [`GPU_TARGET`] on a GPU; unpaced on a CPU driver.
    #[default]
    Auto,
    /// One submission per pass, whatever it costs.
    Unpaced,
    /// Submissions of about this long.
    Target(Duration),
}

impl Pacing {
    /// The target per submission on a device that is (or is not) a CPU driver.
    pub fn target(self, cpu: bool) -> Option<Duration> {
        match self {
            Pacing::Auto => (!cpu).then_some(GPU_TARGET),
            Pacing::Unpaced => None,
            Pacing::Target(t) => Some(t),
        }
    }
}

/// A submission: `dispatches` whole dispatches over tiles of `rows` rows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Chunk {
    pub dispatches: u32,
    pub rows: u32,
}

/// Sizes submissions from the time of the previous ones (see the module header).
#[derive(Clone, Debug)]
pub struct Pacer {
    target: Option<Duration>,
    /// Units (dispatch × row) per second, from the last measured submission.
    rate: Option<f64>,
    /// Units of the last measured submission.
    last_units: f64,
    /// Submissions measured, and the longest of them (seconds).
    pub submissions: u64,
    pub longest: f64,
    /// Seconds of each measured submission, in order (what the tests check).
    pub history: Vec<f64>,
}

impl Pacer {
    pub fn new(target: Option<Duration>) -> Self {
        Pacer {
            target,
            rate: None,
            last_units: 0.0,
            submissions: 0,
            longest: 0.0,
            history: Vec::new(),
        }
    }

    pub fn target(&self) -> Option<Duration> {
        self.target
    }

    /// The next submission of a pass of `dispatches` dispatches, each taking `per_dispatch`
    /// samples per pixel, over an image of `width` × `height`; the whole pass when unpaced.
    pub fn next(&self, dispatches: u32, per_dispatch: u32, width: u32, height: u32) -> Chunk {
        let whole = Chunk {
            dispatches: dispatches.max(1),
            rows: height,
        };
        let Some(target) = self.target else {
            return whole;
        };
        let budget = match self.rate {
            Some(rate) => (FILL * target.as_secs_f64() * rate).min(GROWTH * self.last_units),
            None => {
                (FIRST_SAMPLES / (width.max(1) as u64 * per_dispatch.max(1) as u64)).max(1) as f64
            }
        };
        let pass_units = whole.dispatches as f64 * height as f64;
        if budget >= pass_units {
            whole
        } else if budget >= height as f64 {
            Chunk {
                dispatches: ((budget / height as f64) as u32).clamp(1, whole.dispatches),
                rows: height,
            }
        } else {
            Chunk {
                dispatches: 1,
                rows: (budget as u32).clamp(1, height),
            }
        }
    }

    /// Records that a submission of `units` (dispatches × rows) took `seconds`.
    pub fn record(&mut self, units: f64, seconds: f64) {
        self.submissions += 1;
        self.longest = self.longest.max(seconds);
        self.history.push(seconds);
        self.last_units = units;
        // A submission too short to time (a clock tick) says only that the device is fast.
        self.rate = Some(units / seconds.max(1e-4));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unpaced_is_the_whole_pass() {
        let p = Pacer::new(None);
        assert_eq!(
            p.next(7, 8, 512, 300),
            Chunk {
                dispatches: 7,
                rows: 300
            }
        );
    }

    #[test]
    fn starts_small_and_follows_the_measured_rate() {
        let mut p = Pacer::new(Some(Duration::from_millis(100)));
        // First: one dispatch (1 sample per pixel) over 65536 / 1024 = 64 rows.
        let c = p.next(32, 1, 1024, 1024);
        assert_eq!(
            c,
            Chunk {
                dispatches: 1,
                rows: 64
            }
        );
        // With 8 samples per dispatch, 8 rows.
        assert_eq!(p.next(32, 8, 1024, 1024).rows, 8);
        // 64 units took 10 ms: 6400 units/s; 60 ms of it is 384 units, capped at 4 × 64 = 256.
        p.record(64.0, 0.010);
        assert_eq!(
            p.next(32, 1, 1024, 1024),
            Chunk {
                dispatches: 1,
                rows: 256
            }
        );
        // A fast device: the whole pass.
        p.record(256.0, 0.0001);
        p.record(1024.0, 0.0001);
        p.record(4096.0, 0.0001);
        p.record(16384.0, 0.0001);
        assert_eq!(
            p.next(32, 1, 1024, 1024),
            Chunk {
                dispatches: 32,
                rows: 1024
            }
        );
        // A slow one: 1024 units in 1 s → 61 units in 60 ms.
        p.record(1024.0, 1.0);
        assert_eq!(
            p.next(32, 1, 1024, 1024),
            Chunk {
                dispatches: 1,
                rows: 61
            }
        );
        // In between: 3 dispatches of the full height.
        p.record(1024.0, 0.02);
        assert_eq!(
            p.next(32, 1, 1024, 1024),
            Chunk {
                dispatches: 3,
                rows: 1024
            }
        );
        assert_eq!(p.submissions, 7);
        assert_eq!(p.longest, 1.0);
    }

    #[test]
    fn auto_paces_gpus_only() {
        assert_eq!(Pacing::Auto.target(true), None);
        assert_eq!(Pacing::Auto.target(false), Some(GPU_TARGET));
        assert_eq!(Pacing::Unpaced.target(false), None);
        let t = Duration::from_millis(5);
        assert_eq!(Pacing::Target(t).target(true), Some(t));
    }
}
