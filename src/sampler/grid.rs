//! Rust twin of `shaders/sampler/grid.wgsl`: the centres of the stratified sampler's N strata,
//! with no jitter and no shuffle. Sample `index` of a pixel is the centre of stratum `index`
//! (the layout of `sampler::stratified`, counted column-major) in every dimension and in every
//! pixel, whatever the seed.
//!
//! # A quadrature rule, not a random sampler
//! The points are deterministic, so a render with them has no variance and is biased: it is
//! the lecture's "16 shadow rays on a uniform grid" (slide 13), the midpoint rule over the
//! strata, to compare with jittered strata (`stratified`). Every dimension of a sample uses the
//! same stratum, so the dimensions are perfectly correlated: with the direct-lighting and
//! irradiance estimators the camera's pixel offset (dimension 0) and the light point
//! (dimension 1) walk the grid together, each light point paired with one pixel offset. At one
//! sample per pixel every value is ½: pixel centres and the light's centre.
//!
//! Like `stratified` it needs the planned count `total`; a sample with `total == 0`,
//! `index ≥ total` or `total > 2^23` is the independent sampler's (the same bits).

use super::independent::{pcg4d, u32_to_unit};
use super::strata::bound;
use super::stratified::stratum_cell;
use super::SamplerInfo;
use crate::integrator::Integrator;

/// The most samples per pixel this sampler places on its grid: the centre of a stratum of width
/// `1/N` is a multiple of `2^-24` computed as `⌈(2a + 1) 2^24 / 2N⌉`, which needs `2N ≤ 2^24`.
pub const MAX_TOTAL: u32 = 1 << 23;

/// Whether sample `index` of `total` is on the grid (otherwise it falls back to independent).
pub fn active(index: u32, total: u32) -> bool {
    index < total && total <= MAX_TOTAL
}

/// The 2D point for dimension `dim` of sample `index` (the same in every pixel when active).
pub fn sample_2d(pixel: u32, index: u32, dim: u32, seed: u32, total: u32) -> [f32; 2] {
    if !active(index, total) {
        let h = pcg4d([pixel, index, dim, seed]);
        return [u32_to_unit(h[0]), u32_to_unit(h[1])];
    }
    let (_, x0, rows, row) = stratum_cell(index, total);
    [
        bound(2 * x0 + rows, 2 * total) as f32 * 5.960_464_5e-8,
        bound(2 * row + 1, 2 * rows) as f32 * 5.960_464_5e-8,
    ]
}

/// The 1D value for dimension `dim`: the centre of interval `index` of the N intervals of
/// `[0, 1)`.
pub fn sample_1d(pixel: u32, index: u32, dim: u32, seed: u32, total: u32) -> f32 {
    if !active(index, total) {
        return u32_to_unit(pcg4d([pixel, index, dim, seed])[0]);
    }
    bound(2 * index + 1, 2 * total) as f32 * 5.960_464_5e-8
}

/// The grid sampler's descriptor (see [`super::SamplerInfo`]).
pub const SAMPLER: SamplerInfo = SamplerInfo {
    name: "grid",
    help: "stratum centres shared by all pixels: deterministic, biased; direct/irradiance only; \
           needs --spp",
    wgsl: "sampler/grid.wgsl",
    sample_1d,
    sample_2d,
    independent_samples: false,
    deterministic: true,
    needs_total: true,
    refuses: &[(
        Integrator::Path,
        "it puts every dimension of a sample at the same stratum centre, so a path's bounces \
         would follow its pixel offset: use it with --integrator direct or irradiance (two \
         dimensions: pixel and light point)",
    )],
};
