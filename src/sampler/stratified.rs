//! Rust twin of `shaders/sampler/stratified.wgsl`: jittered stratification of every dimension
//! pair, padded across pairs by a per-(pixel, dimension, seed) shuffle of the strata.
//!
//! # Layout of N strata in the square, for any N
//! With `m = ⌊√N⌋` columns, `N = q·m + r` (`0 ≤ r < m`): the first `r` columns hold `q + 1`
//! strata each and the others `q`. Column `c` is `rows_c / N` wide, so each of its `rows_c`
//! strata (stacked in y, `1 / rows_c` high) has area exactly `1/N`; column edges fall on
//! multiples of `1/N`, at `(c·q + min(c, r)) / N`. Strata are near-square (aspect ratio at most
//! `(q + 1)² / N = 1 + O(1/√N)`), and when N is a perfect square this is the usual √N × √N grid;
//! N = 2 and 3 (`m = 1`) degenerate to horizontal strips. Stratum
//! `t` counts column-major: through the tall columns first, then the short ones.
//!
//! Sample `index` of the pixel goes to stratum `permute(index, N, key(pixel, dim, seed))` and is
//! jittered uniformly inside it. A 1D dimension splits `[0, 1)` into N intervals the same way.
//!
//! # When the total is unknown
//! Strata need the planned count `total`. A sample with `total == 0` (a time-limited render),
//! `index ≥ total`, or `total > 2^24` is drawn by the independent sampler instead (the same bits
//! as `independent`), so such a render stays unbiased; the CLI refuses `--time` without `--spp`
//! for this sampler (`SamplerKind::needs_total`).

use super::independent::{pcg4d, u32_to_unit};
use super::strata::{isqrt, mask, permute, unit_in, KEY_TAG, MAX_TOTAL};
use super::SamplerInfo;

/// Whether sample `index` of `total` is stratified (otherwise it falls back to independent).
pub fn active(index: u32, total: u32) -> bool {
    index < total && total <= MAX_TOTAL
}

/// Which stratum `t < n` lies in: its column `c`, the column's first fine `1/n` interval `x0`,
/// the column's stratum count `rows`, and the stratum's row in it.
pub fn stratum_cell(t: u32, n: u32) -> (u32, u32, u32, u32) {
    let m = isqrt(n);
    let q = n / m;
    let r = n - q * m;
    let big = r * (q + 1);
    let tall = t < big;
    let rows = q + tall as u32;
    let c0 = if tall { 0 } else { r };
    let t0 = t - if tall { 0 } else { big };
    let cc = t0 / rows;
    let row = t0 - cc * rows;
    let c = c0 + cc;
    (c, c * q + c.min(r), rows, row)
}

/// The 2D point for dimension `dim` (the sampler call's number) of sample `index` in `pixel`.
pub fn sample_2d(pixel: u32, index: u32, dim: u32, seed: u32, total: u32) -> [f32; 2] {
    let h = pcg4d([pixel, index, dim, seed]);
    if !active(index, total) {
        return [u32_to_unit(h[0]), u32_to_unit(h[1])];
    }
    let key = pcg4d([pixel, KEY_TAG, dim, seed]);
    let t = permute(index, total, mask(total), key[0], key[1]);
    let (_, x0, rows, row) = stratum_cell(t, total);
    [
        unit_in(x0, x0 + rows, total, h[0]),
        unit_in(row, row + 1, rows, h[1]),
    ]
}

/// The 1D value for dimension `dim`: one sample in each of the N intervals of `[0, 1)`
/// ([`super::strata::sample_1d`], shared with the other stratifying sampler).
pub use super::strata::sample_1d;

/// The stratified sampler's descriptor (see [`super::SamplerInfo`]).
pub const SAMPLER: SamplerInfo = SamplerInfo {
    name: "stratified",
    help: "jittered strata for every dimension pair, shuffled across pairs (needs --spp)",
    wgsl: "sampler/stratified.wgsl",
    sample_1d,
    sample_2d,
    independent_samples: false,
    deterministic: false,
    needs_total: true,
    refuses: &[],
};
