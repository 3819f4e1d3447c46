//! Process CPU time, the steadier clock on a shared machine: it counts every thread of this
//! process (lavapipe's worker threads included) and not the other tenants' work.

/// CPU seconds (user + system) used by this process so far, from `/proc/self/stat`; `None`
/// where that file does not exist.
pub fn process_cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the command name, which is in parentheses and may contain spaces.
    let rest = &stat[stat.rfind(')')? + 2..];
    let fields: Vec<&str> = rest.split_whitespace().collect();
    // utime and stime are fields 14 and 15 of the whole line, 12 and 13 after the name.
    let utime: f64 = fields.get(11)?.parse().ok()?;
    let stime: f64 = fields.get(12)?.parse().ok()?;
    Some((utime + stime) / clock_ticks_per_second())
}

/// Linux reports times in USER_HZ ticks, 100 on every mainstream architecture.
fn clock_ticks_per_second() -> f64 {
    100.0
}

/// A stopwatch for both wall and process CPU time.
#[derive(Clone, Copy, Debug)]
pub struct Stopwatch {
    wall: std::time::Instant,
    cpu: Option<f64>,
}

impl Stopwatch {
    pub fn start() -> Self {
        Stopwatch {
            wall: std::time::Instant::now(),
            cpu: process_cpu_seconds(),
        }
    }

    pub fn wall(&self) -> f64 {
        self.wall.elapsed().as_secs_f64()
    }

    /// CPU seconds since the start, or `None` where unavailable.
    pub fn cpu(&self) -> Option<f64> {
        Some(process_cpu_seconds()? - self.cpu?)
    }
}
