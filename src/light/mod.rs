//! Lights that are not triangles of the scene. The emissive triangles (area lights) are part of
//! the scene model (`scene::AreaLight`) and sampled by `shaders/render/lights.wgsl`; the
//! environment (`environment.rs`, WGSL twin `shaders/light/environment.wgsl`) surrounds the
//! scene and is chosen on the command line (`--env`, `--env-color`).

pub mod environment;

pub use environment::{EnvMap, EnvSource, Environment};
