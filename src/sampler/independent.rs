//! Rust twin of `shaders/sampler/independent.wgsl`.

use super::SamplerInfo;
/// pcg4d (Jarzynski & Olano 2020): the hash behind the independent sampler.
pub fn pcg4d(v: [u32; 4]) -> [u32; 4] {
    let mut v = v.map(|x| x.wrapping_mul(1664525).wrapping_add(1013904223));
    v[0] = v[0].wrapping_add(v[1].wrapping_mul(v[3]));
    v[1] = v[1].wrapping_add(v[2].wrapping_mul(v[0]));
    v[2] = v[2].wrapping_add(v[0].wrapping_mul(v[1]));
    v[3] = v[3].wrapping_add(v[1].wrapping_mul(v[2]));
    v = v.map(|x| x ^ (x >> 16));
    v[0] = v[0].wrapping_add(v[1].wrapping_mul(v[3]));
    v[1] = v[1].wrapping_add(v[2].wrapping_mul(v[0]));
    v[2] = v[2].wrapping_add(v[0].wrapping_mul(v[1]));
    v[3] = v[3].wrapping_add(v[1].wrapping_mul(v[2]));
    v
}

/// The top 24 bits of `x` as a float in `[0, 1)`.
pub fn u32_to_unit(x: u32) -> f32 {
    (x >> 8) as f32 * 5.960_464_5e-8
}

/// The independent sampler's 2D point for dimension pair `dim` of sample `index` in `pixel`.
pub fn sample_2d(pixel: u32, index: u32, dim: u32, seed: u32) -> [f32; 2] {
    let h = pcg4d([pixel, index, dim, seed]);
    [u32_to_unit(h[0]), u32_to_unit(h[1])]
}

/// The independent sampler's 1D value for dimension `dim`: the first half of that call's pair.
pub fn sample_1d(pixel: u32, index: u32, dim: u32, seed: u32) -> f32 {
    sample_2d(pixel, index, dim, seed)[0]
}

/// The independent sampler's descriptor (see [`super::SamplerInfo`]).
pub const SAMPLER: SamplerInfo = SamplerInfo {
    name: "independent",
    help: "a counter-based hash: independent uniform numbers",
    wgsl: "sampler/independent.wgsl",
    sample_1d: |p, i, d, s, _| sample_1d(p, i, d, s),
    sample_2d: |p, i, d, s, _| sample_2d(p, i, d, s),
    independent_samples: true,
    deterministic: false,
    needs_total: false,
    refuses: &[],
};
