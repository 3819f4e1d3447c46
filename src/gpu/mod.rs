//! The GPU side: device, buffers and kernel helpers shared by every kernel driver.

pub mod cache;
pub mod context;
pub mod surface;
pub mod util;

pub use context::GpuContext;
