//! pathlab: a Monte Carlo renderer and estimator laboratory.
//!
//! The host (this crate) loads a scene, builds a BVH and drives WGSL compute kernels through
//! wgpu on Vulkan. Each module here has its kernels beside it under `shaders/` at the mirrored
//! path (`src/sampler/sobol.rs` ↔ `shaders/sampler/sobol.wgsl`); `shader` composes them.

pub mod bsdf;
pub mod bvh;
pub mod cli;
pub mod closed_form;
pub mod converge;
pub mod diff;
pub mod figures;
pub mod geometry;
pub mod gpu;
pub mod integrator;
pub mod light;
pub mod output;
pub mod plot;
pub mod preview;
pub mod registry;
pub mod render;
pub mod sampler;
pub mod scene;
pub mod shader;
pub mod stats;
pub mod stress;
pub mod texture;
pub mod timing;
pub mod warp;
