//! Rust twin of `shaders/sampler/lhs.wgsl`: N-rooks (Latin hypercube) sampling. Every dimension
//! is stratified alone: coordinate `x = (π(index) + jitter) / N` with its own permutation `π` of
//! `[0, N)` per (pixel, dimension, coordinate, seed), so each of the N intervals of width `1/N`
//! holds exactly one sample in every dimension, at a cost linear in N (a full grid in s dimensions
//! would need N^s samples). The 2D points are only stratified in their projections.
//!
//! Like `stratified`, a sample with `total == 0`, `index ≥ total` or `total > 2^24` falls back to
//! the independent sampler's bits.

use super::independent::{pcg4d, u32_to_unit};
use super::strata::{mask, permute, unit_in, KEY_TAG, MAX_TOTAL};
use super::SamplerInfo;

/// Whether sample `index` of `total` is stratified (otherwise it falls back to independent).
pub fn active(index: u32, total: u32) -> bool {
    index < total && total <= MAX_TOTAL
}

/// The 2D point for dimension `dim` (the sampler call's number) of sample `index` in `pixel`.
pub fn sample_2d(pixel: u32, index: u32, dim: u32, seed: u32, total: u32) -> [f32; 2] {
    let h = pcg4d([pixel, index, dim, seed]);
    if !active(index, total) {
        return [u32_to_unit(h[0]), u32_to_unit(h[1])];
    }
    let key = pcg4d([pixel, KEY_TAG, dim, seed]);
    let w = mask(total);
    let x = permute(index, total, w, key[0], key[2]);
    let y = permute(index, total, w, key[1], key[3]);
    [
        unit_in(x, x + 1, total, h[0]),
        unit_in(y, y + 1, total, h[1]),
    ]
}

/// The 1D value for dimension `dim`: one sample in each of the N intervals of `[0, 1)`
/// ([`super::strata::sample_1d`], shared with the other stratifying sampler).
pub use super::strata::sample_1d;

/// The Latin-hypercube sampler's descriptor (see [`super::SamplerInfo`]).
pub const SAMPLER: SamplerInfo = SamplerInfo {
    name: "lhs",
    help: "N-rooks (Latin hypercube): every dimension stratified alone (needs --spp)",
    wgsl: "sampler/lhs.wgsl",
    sample_1d,
    sample_2d,
    independent_samples: false,
    deterministic: false,
    needs_total: true,
    refuses: &[],
};
