//! Exact stratum arithmetic shared by the stratified and Latin-hypercube samplers: the Rust twin
//! of the `strat_*` helpers in `shaders/sampler/stratified.wgsl` and the `lhs_*` helpers in
//! `shaders/sampler/lhs.wgsl` (those two files carry the same code under their own prefixes,
//! since each sampler file is compiled alone).
//!
//! Every value is a multiple of 2^-24 in `[0, 1)`, like the independent sampler's. A point meant
//! for the interval `[a/n, b/n)` is an integer `r` with `bound(a, n) ≤ r < bound(b, n)`, where
//! `bound(a, n) = ⌈a · 2^24 / n⌉`; so `r · 2^-24` lies in that interval exactly, with no rounding
//! at the edges, and strata never overlap. Integer results are computed exactly whatever the
//! precision of the device's float division (a float estimate is corrected with exact integer
//! arithmetic), which is what keeps the GPU and this twin bit-identical.

/// The most samples per pixel these samplers stratify: beyond it a stratum would be narrower
/// than the 2^-24 grid of the values. Larger totals fall back to the independent sampler.
pub const MAX_TOTAL: u32 = 1 << 24;

/// The key slot used in place of a sample index when hashing per-(pixel, dimension, seed)
/// permutation keys; sample indices that are stratified are below `MAX_TOTAL`, so key inputs
/// never coincide with jitter inputs.
pub const KEY_TAG: u32 = 0xffff_ffff;

// ---------------------------------------------------------------------------------------------
// Exact integer helpers
// ---------------------------------------------------------------------------------------------

/// `⌈a · 2^24 / n⌉` for `a ≤ n`, `1 ≤ n ≤ 2^24`. A float estimate (off by a few units at most) is
/// corrected until `bound · n − a · 2^24` lies in `[0, n)`; that difference is at most a few `n`
/// in magnitude, so wrapping 32-bit arithmetic computes it exactly.
pub fn bound(a: u32, n: u32) -> u32 {
    let mut b = (a as f32 * (16_777_216.0 / n as f32)) as u32;
    let ni = n as i32;
    let mut d = b.wrapping_mul(n).wrapping_sub(a << 24) as i32;
    while d < 0 {
        b += 1;
        d += ni;
    }
    while d >= ni {
        b -= 1;
        d -= ni;
    }
    b
}

/// A point of `[a/n, b/n)` (`a < b ≤ n`) placed by the jitter bits `j`: the top 24 bits of `j`
/// pick one of the 2^-24 grid points inside (a single rounded product, then truncation: the same
/// bits on every IEEE device).
pub fn unit_in(a: u32, b: u32, n: u32, j: u32) -> f32 {
    let lo = bound(a, n);
    let w = bound(b, n) - lo;
    let k = ((j >> 8) as f32 * (w as f32 * 5.960_464_5e-8)) as u32;
    (lo + k.min(w - 1)) as f32 * 5.960_464_5e-8
}

/// The smallest `2^b − 1 ≥ n − 1`: the bit mask of the permutation domain for `[0, n)`.
pub fn mask(n: u32) -> u32 {
    if n <= 1 {
        0
    } else {
        u32::MAX >> (n - 1).leading_zeros()
    }
}

/// `⌊√n⌋` for `n ≤ 2^24`: a float estimate corrected in integers.
pub fn isqrt(n: u32) -> u32 {
    let mut m = (n as f32).sqrt() as u32;
    while m * m > n {
        m -= 1;
    }
    while (m + 1) * (m + 1) <= n {
        m += 1;
    }
    m
}

// ---------------------------------------------------------------------------------------------
// Keyed permutation of [0, n) without storage
// ---------------------------------------------------------------------------------------------

/// The position of `i` in a pseudo-random permutation of `[0, n)` chosen by `key` and `rot`
/// (`mask` = `mask(n)`). As in Kensler 2013 ("Correlated Multi-Jittered Sampling", §3) a keyed bijection of
/// the b-bit integers `[0, 2^b)` is applied repeatedly until the value falls below `n` (cycle
/// walking), which restricts it to a bijection of `[0, n)`; since `2^b < 2n`, fewer than two
/// rounds are expected. The round is our own: key xors and additions, odd multiplications and
/// xor-shifts of the masked bits, each invertible on the low b bits (products and sums carry only
/// upward, and the masked right shifts bring only low bits down), with one shift of half the width
/// so that high bits reach low ones for every n. A final rotation by `rot mod n` makes the
/// position of each `i` uniform over `[0, n)` (to within `n / 2^32`) for random keys, which is
/// what keeps padded dimension pairs of one sample independent and uniform.
pub fn permute(i: u32, n: u32, mask: u32, key: u32, rot: u32) -> u32 {
    let half = mask.count_ones().div_ceil(2);
    let mut i = i;
    loop {
        i ^= key;
        i = i.wrapping_mul(0xa3d8_c8b5);
        i ^= (i & mask) >> half;
        i = i.wrapping_mul((key >> 16) | 1);
        i ^= (i & mask) >> 1;
        i = i.wrapping_add(key >> 8);
        i = i.wrapping_mul(0x5f35_6495);
        i ^= (i & mask) >> half;
        i ^= (i & mask) >> 2;
        i = i.wrapping_mul(0x2c2c_57ed);
        i ^= (i & mask) >> 3;
        i &= mask;
        if i < n {
            break;
        }
    }
    let t = i + rot % n;
    if t >= n {
        t - n
    } else {
        t
    }
}

/// One sample in each of the N = `total` intervals of `[0, 1)`: sample `index` goes to interval
/// `permute(index, N, key(pixel, dim, seed))`, jittered inside it; samples with `total == 0`,
/// `index ≥ total` or `total > 2^24` are the independent sampler's. The 1D dimension of both the
/// stratified and the Latin-hypercube sampler (a 1D Latin hypercube is a stratification).
pub fn sample_1d(pixel: u32, index: u32, dim: u32, seed: u32, total: u32) -> f32 {
    let h = super::independent::pcg4d([pixel, index, dim, seed]);
    if !(index < total && total <= MAX_TOTAL) {
        return super::independent::u32_to_unit(h[0]);
    }
    let key = super::independent::pcg4d([pixel, KEY_TAG, dim, seed]);
    let t = permute(index, total, mask(total), key[0], key[1]);
    unit_in(t, t + 1, total, h[0])
}
