//! Rust twin of `shaders/sampler/fixed.wgsl`: one random sequence shared by every pixel, the
//! lecture's demonstration (slide 12) of what correlated errors look like. It is the independent
//! sampler's hash with the pixel term held at 0, so every pixel sees exactly the stream that
//! `independent` gives pixel 0. Within a pixel the samples are independent and uniform, so each
//! pixel converges like `independent`; across pixels the errors are the same function of one
//! sequence, so they do not average out over the image and show up as structure, not noise.

use super::independent;
use super::SamplerInfo;

/// The 2D point for dimension `dim` of sample `index`, whatever the pixel.
pub fn sample_2d(index: u32, dim: u32, seed: u32) -> [f32; 2] {
    independent::sample_2d(0, index, dim, seed)
}

/// The 1D value for dimension `dim` of sample `index`, whatever the pixel.
pub fn sample_1d(index: u32, dim: u32, seed: u32) -> f32 {
    independent::sample_1d(0, index, dim, seed)
}

/// The fixed sampler's descriptor (see [`super::SamplerInfo`]). Its samples are independent
/// within a pixel, but every pixel uses the same ones, so pixel errors are perfectly correlated
/// and an estimate that pools pixels would be wrong if it assumed independence: it does not
/// claim independent samples.
pub const SAMPLER: SamplerInfo = SamplerInfo {
    name: "fixed",
    help: "one random sequence shared by all pixels (errors show as structure, not noise)",
    wgsl: "sampler/fixed.wgsl",
    sample_1d: |_, i, d, s, _| sample_1d(i, d, s),
    sample_2d: |_, i, d, s, _| sample_2d(i, d, s),
    independent_samples: false,
    deterministic: false,
    needs_total: false,
    refuses: &[],
};
