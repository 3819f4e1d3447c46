// ---------------------------------------------------------------------------------------------
// Strata shared by the stratified, lhs and grid samplers; the Rust twin is src/sampler/strata.rs
// (with `stratum_cell` in src/sampler/stratified.rs).
//
// N strata of the unit square: m = floor(sqrt(N)) columns, N = q*m + r; the first r columns hold
// q + 1 strata, the rest q; column c is rows_c/N wide and its strata 1/rows_c high (area 1/N
// each). Values are multiples of 2^-24 whose interval is exact (integer bounds
// ceil(a 2^24 / n), `unit_bound`).
// ---------------------------------------------------------------------------------------------
#define_import_path pathlab::sampler::strata

#import pathlab::sampler::hash::{Stream, stream_hash, stream_key, u32_to_unit, unit_bound}

// A grid point of [a/n, b/n) picked by the top 24 bits of j.
fn strata_unit(a: u32, b: u32, n: u32, j: u32) -> f32 {
    let lo = unit_bound(a, n);
    let w = unit_bound(b, n) - lo;
    let k = u32(f32(j >> 8u) * (f32(w) * 5.9604645e-8));
    return f32(lo + min(k, w - 1u)) * 5.9604645e-8;
}

// The permutation domain 2^b - 1 >= n - 1 of `strata_permute` for n >= 1.
fn strata_mask(n: u32) -> u32 {
    return select(0xffffffffu >> countLeadingZeros(n - 1u), 0u, n == 1u);
}

// Keyed permutation of [0, n): cycle walking a keyed bijection of [0, mask + 1), then a
// rotation by rot mod n that makes each position uniform over [0, n).
fn strata_permute(i_in: u32, n: u32, mask: u32, key: u32, rot: u32) -> u32 {
    let half = (countOneBits(mask) + 1u) / 2u;
    var i = i_in;
    loop {
        i ^= key;
        i *= 0xa3d8c8b5u;
        i ^= (i & mask) >> half;
        i *= (key >> 16u) | 1u;
        i ^= (i & mask) >> 1u;
        i += key >> 8u;
        i *= 0x5f356495u;
        i ^= (i & mask) >> half;
        i ^= (i & mask) >> 2u;
        i *= 0x2c2c57edu;
        i ^= (i & mask) >> 3u;
        i &= mask;
        if i < n { break; }
    }
    let t = i + rot % n;
    return select(t, t - n, t >= n);
}

// (q, r) of the column layout of n strata: q strata per short column, r tall columns.
fn strata_columns(n: u32) -> vec2<u32> {
    var m = u32(sqrt(f32(n)));
    while m * m > n { m -= 1u; }
    while (m + 1u) * (m + 1u) <= n { m += 1u; }
    let q = n / m;
    return vec2<u32>(q, n - q * m);
}

// Stratum t of the layout (q, r), counted column-major: (x0, rows, row) with the column spanning
// [x0/N, (x0 + rows)/N) and the stratum [row/rows, (row + 1)/rows) in it.
fn stratum_cell(t: u32, q: u32, r: u32) -> vec3<u32> {
    let big = r * (q + 1u);
    let tall = t < big;
    let rows = select(q, q + 1u, tall);
    let t0 = select(t - big, t, tall);
    let cc = t0 / rows;
    let row = t0 - cc * rows;
    let c = select(r, 0u, tall) + cc;
    let x0 = c * q + min(c, r);
    return vec3<u32>(x0, rows, row);
}

// Shared defs from src/sampler/strata.rs: the tag of the per-pixel keys of the permutations
// (`KEY_TAG`), and the most strata (`MAX_TOTAL`; beyond, samples fall back to independent).
const STRATA_KEY_TAG: u32 = #{STRATA_KEY_TAG}u;
const STRATA_MAX_TOTAL: u32 = #{STRATA_MAX_TOTAL}u;

// One value of call `d` in each of the n intervals of [0, 1) (n = 0: the independent sampler's
// value): the 1D dimension of both the stratified and the Latin-hypercube sampler.
fn strata_1d(st: Stream, d: u32, n: u32, mask: u32) -> f32 {
    let h = stream_hash(st, d);
    if n == 0u {
        return u32_to_unit(h.x);
    }
    let key = stream_key(st, STRATA_KEY_TAG, d);
    let t = strata_permute(st.index, n, mask, key.x, key.y);
    return strata_unit(t, t + 1u, n, h.x);
}
