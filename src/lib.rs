//! pathlab: a Monte Carlo renderer and estimator laboratory.
//!
//! The host (this crate) loads a scene, builds a BVH and drives WGSL compute kernels through
//! wgpu on Vulkan. Each module here has its kernels beside it under `shaders/` with the same
//! name.

pub mod bvh;
pub mod converge;
pub mod figures;
pub mod geometry;
pub mod gpu;
pub mod integrator;
pub mod output;
pub mod plot;
pub mod preview;
pub mod render;
pub mod sampler;
pub mod sampling;
pub mod scene;
pub mod stats;
pub mod stress;
pub mod timing;
