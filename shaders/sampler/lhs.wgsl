// ---------------------------------------------------------------------------------------------
// Latin hypercube (N-rooks) sampler: every dimension stratified alone.
//
// Coordinate x = (pi(index) + jitter) / N with an independent permutation pi of [0, N) per
// (pixel, dimension, coordinate, seed), N = total: each interval of width 1/N holds exactly one
// sample in every dimension. Samples with total = 0, index >= total or total > 2^24 are the
// independent sampler's. Values are multiples of 2^-24 with exact interval bounds; the Rust
// twin is src/sampler/lhs.rs (helpers in src/sampler/strata.rs).
// ---------------------------------------------------------------------------------------------

struct Sampler {
    pixel: u32,
    index: u32,
    seed: u32,
    dim: u32,
    n: u32,     // intervals; 0 when this sample falls back to independent
    mask: u32,  // permutation domain 2^b - 1 >= n - 1
}

// A grid point of [a/n, b/n) picked by the top 24 bits of j.
fn lhs_unit(a: u32, b: u32, n: u32, j: u32) -> f32 {
    let lo = unit_bound(a, n);
    let w = unit_bound(b, n) - lo;
    let k = u32(f32(j >> 8u) * (f32(w) * 5.9604645e-8));
    return f32(lo + min(k, w - 1u)) * 5.9604645e-8;
}

// Keyed permutation of [0, n): cycle walking a keyed bijection of [0, mask + 1), then a
// rotation by rot mod n that makes each position uniform over [0, n).
fn lhs_permute(i_in: u32, n: u32, mask: u32, key: u32, rot: u32) -> u32 {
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

fn sampler_start(pixel: u32, index: u32, seed: u32, total: u32) -> Sampler {
    var s = Sampler(pixel, index, seed, 0u, 0u, 0u);
    if index < total && total <= 16777216u {
        s.n = total;
        s.mask = select(0xffffffffu >> countLeadingZeros(total - 1u), 0u, total == 1u);
    }
    return s;
}

// One stratified coordinate: interval pi(index) of n, jittered by j.
fn lhs_coord(s: ptr<function, Sampler>, key: u32, rot: u32, j: u32) -> f32 {
    let x = lhs_permute((*s).index, (*s).n, (*s).mask, key, rot);
    return lhs_unit(x, x + 1u, (*s).n, j);
}

fn sampler_next_2d(s: ptr<function, Sampler>) -> vec2<f32> {
    let d = (*s).dim;
    (*s).dim += 1u;
    let h = pcg4d(vec4<u32>((*s).pixel, (*s).index, d, (*s).seed));
    if (*s).n == 0u {
        return vec2<f32>(u32_to_unit(h.x), u32_to_unit(h.y));
    }
    let key = pcg4d(vec4<u32>((*s).pixel, 0xffffffffu, d, (*s).seed));
    return vec2<f32>(lhs_coord(s, key.x, key.z, h.x), lhs_coord(s, key.y, key.w, h.y));
}

fn sampler_next_1d(s: ptr<function, Sampler>) -> f32 {
    let d = (*s).dim;
    (*s).dim += 1u;
    let h = pcg4d(vec4<u32>((*s).pixel, (*s).index, d, (*s).seed));
    if (*s).n == 0u {
        return u32_to_unit(h.x);
    }
    let key = pcg4d(vec4<u32>((*s).pixel, 0xffffffffu, d, (*s).seed));
    return lhs_coord(s, key.x, key.y, h.x);
}
