//! Rust twin of `shaders/sampler/sobol.wgsl`: the Sobol (0,2)-sequence with hash-based Owen
//! scrambling and per-pair shuffling, after Burley 2020, "Practical Hash-based Owen Scrambling"
//! (JCGT 9(4)).
//!
//! # Which Sobol dimensions
//! Every 2D call uses Sobol dimensions 0 and 1 (the only pair of the sequence that is a
//! (0,2)-sequence) and every 1D call dimension 0, with the sample index shuffled independently per
//! call ("padding", Kollig & Keller 2002): consecutive dimension pairs of one sample are then
//! decorrelated, while each pair alone keeps the full 2D net structure.
//! - Dimension 0: van der Corput, the identity generator matrix, i.e. bit reversal of the index.
//! - Dimension 1: Joe & Kuo, "Constructing Sobol sequences with better two-dimensional
//!   projections" (SIAM J. Sci. Comput. 30, 2008), file `new-joe-kuo-6.21201`, first entry
//!   `d = 2, s = 1, a = 0, m_1 = 1`: primitive polynomial `x + 1`, recurrence
//!   `m_k = 2 m_{k−1} ⊕ m_{k−1}` (1, 3, 5, 15, 17, …), direction numbers `v_k = m_k / 2^k`.
//!   Its generator matrix is Pascal's triangle mod 2: index bit `j` sets output bit `i` (weight
//!   `2^−(i+1)`) iff `i ⊆ j` as bit sets (Lucas), so the point is the bit reversal of a 5-step
//!   superset-xor transform of the index. [`direction_numbers`] builds the table from the
//!   recurrence, and the tests check the transform against it.
//!
//! # Scrambling
//! `nested_uniform_scramble(v, s)` = bit-reverse, Laine–Karras-style hash (each output bit depends
//! only on itself and the bits below it, with the paper's improved constants), bit-reverse: an
//! Owen scramble of the 32-bit fraction `v`. Per call, one pcg4d of (pixel, tag, dimension, seed)
//! gives three seeds: the index shuffle and the two coordinates' scrambles. Shuffling by a nested
//! uniform scramble maps the first 2^k indices onto an aligned block of 2^k consecutive Sobol
//! indices, so every prefix of length 2^k is a scrambled (0,k,2)-net: the sequence is progressive
//! and needs no `total`.

use super::independent::{pcg4d, u32_to_unit};
use super::SamplerInfo;

/// The index slot used when hashing the per-call seeds (Sobol never hashes the sample index).
pub const SEED_TAG: u32 = 0x50b0_1d1d;

/// The Laine–Karras-style permutation of a bit-reversed value (Burley 2020, §3, improved
/// constants): `x + seed` and `x ⊕ x·c` with even `c` only let lower bits affect higher ones.
pub fn lk_hash(x: u32, seed: u32) -> u32 {
    let mut x = x.wrapping_add(seed);
    x ^= x.wrapping_mul(0x6c50_b47c);
    x ^= x.wrapping_mul(0xb82f_1e52);
    x ^= x.wrapping_mul(0xc7af_e638);
    x ^= x.wrapping_mul(0x8d22_f6e6);
    x
}

/// An Owen scramble of the 32-bit binary fraction `v`.
pub fn nested_uniform_scramble(v: u32, seed: u32) -> u32 {
    lk_hash(v.reverse_bits(), seed).reverse_bits()
}

/// Bit `i` of the result is the xor of the bits `j` of `x` with `i ⊆ j`: five butterfly steps,
/// one per bit of the 5-bit position.
pub fn superset_xor(x: u32) -> u32 {
    let mut z = x;
    z ^= (z & 0xaaaa_aaaa) >> 1;
    z ^= (z & 0xcccc_cccc) >> 2;
    z ^= (z & 0xf0f0_f0f0) >> 4;
    z ^= (z & 0xff00_ff00) >> 8;
    z ^= (z & 0xffff_0000) >> 16;
    z
}

/// Sobol dimension 1 of `index` as a 32-bit fraction.
pub fn sobol_dim1(index: u32) -> u32 {
    superset_xor(index).reverse_bits()
}

/// The 32 direction numbers `v_k · 2^32` of a Sobol dimension from Joe–Kuo's parameters: degree
/// `s`, polynomial coefficients `a` (bits, highest first, as in their file) and initial `m_1..m_s`.
pub fn direction_numbers(s: u32, a: u32, m_init: &[u32]) -> [u32; 32] {
    let s = s as usize;
    assert_eq!(m_init.len(), s, "Joe–Kuo gives s initial m values");
    let mut m = [0u64; 32];
    for k in 0..32 {
        m[k] = if k < s {
            m_init[k] as u64
        } else {
            // m_k = 2 a_1 m_{k−1} ⊕ 2² a_2 m_{k−2} ⊕ … ⊕ 2^{s−1} a_{s−1} m_{k−s+1} ⊕ 2^s m_{k−s} ⊕ m_{k−s}
            let mut v = (m[k - s] << s) ^ m[k - s];
            for i in 1..s {
                if (a >> (s - 1 - i)) & 1 == 1 {
                    v ^= m[k - i] << i;
                }
            }
            v
        };
    }
    std::array::from_fn(|k| (m[k] << (31 - k)) as u32)
}

/// The Sobol point of `index` for direction numbers `v` (the generator matrix definition).
pub fn sobol_by_directions(index: u32, v: &[u32; 32]) -> u32 {
    (0..32)
        .filter(|&j| (index >> j) & 1 == 1)
        .fold(0, |acc, j| acc ^ v[j])
}

/// The shuffled index and the coordinates' scramble seeds of call `dim`.
fn seeds(pixel: u32, index: u32, dim: u32, seed: u32) -> (u32, [u32; 4]) {
    let k = pcg4d([pixel, SEED_TAG, dim, seed]);
    (nested_uniform_scramble(index, k[0]), k)
}

/// The 2D point for dimension `dim` (the sampler call's number) of sample `index` in `pixel`.
pub fn sample_2d(pixel: u32, index: u32, dim: u32, seed: u32) -> [f32; 2] {
    let (i, k) = seeds(pixel, index, dim, seed);
    // Dimension 0 is reverse_bits(i), so its scramble reverse(lk(reverse(·))) starts from i.
    let x = lk_hash(i, k[1]).reverse_bits();
    let y = lk_hash(superset_xor(i), k[2]).reverse_bits();
    [u32_to_unit(x), u32_to_unit(y)]
}

/// The 1D value for dimension `dim`: scrambled van der Corput.
pub fn sample_1d(pixel: u32, index: u32, dim: u32, seed: u32) -> f32 {
    let (i, k) = seeds(pixel, index, dim, seed);
    u32_to_unit(lk_hash(i, k[1]).reverse_bits())
}

/// The Sobol sampler's descriptor (see [`super::SamplerInfo`]).
pub const SAMPLER: SamplerInfo = SamplerInfo {
    name: "sobol",
    help: "Owen-scrambled Sobol (0,2)-sequence, shuffled across pairs (Burley 2020)",
    wgsl: "sampler/sobol.wgsl",
    sample_1d: |p, i, d, s, _| sample_1d(p, i, d, s),
    sample_2d: |p, i, d, s, _| sample_2d(p, i, d, s),
    independent_samples: false,
    deterministic: false,
    needs_total: false,
    refuses: &[],
};
