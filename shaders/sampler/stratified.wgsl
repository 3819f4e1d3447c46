// ---------------------------------------------------------------------------------------------
// Stratified sampler: jittered strata for every dimension pair, shuffled across pairs.
//
// N = total strata: m = floor(sqrt(N)) columns, N = q*m + r; the first r columns hold q + 1
// strata, the rest q; column c is rows_c/N wide and its strata 1/rows_c high (area 1/N each).
// Sample `index` goes to stratum permute(index, N, keys(pixel, dim, seed)) and is jittered
// inside it; a 1D call uses N intervals of [0, 1). Samples with total = 0, index >= total or
// total > 2^24 are the independent sampler's. Values are multiples of 2^-24 whose stratum is
// exact (integer bounds ceil(a 2^24 / n)); the Rust twin is src/sampler/stratified.rs (with
// the helpers in src/sampler/strata.rs).
// ---------------------------------------------------------------------------------------------

struct Sampler {
    pixel: u32,
    index: u32,
    seed: u32,
    dim: u32,
    n: u32,     // strata; 0 when this sample falls back to independent
    mask: u32,  // permutation domain 2^b - 1 >= n - 1
    q: u32,     // strata per short column
    r: u32,     // tall columns (q + 1 strata)
}

// A grid point of [a/n, b/n) picked by the top 24 bits of j.
fn strat_unit(a: u32, b: u32, n: u32, j: u32) -> f32 {
    let lo = unit_bound(a, n);
    let w = unit_bound(b, n) - lo;
    let k = u32(f32(j >> 8u) * (f32(w) * 5.9604645e-8));
    return f32(lo + min(k, w - 1u)) * 5.9604645e-8;
}

// Keyed permutation of [0, n): cycle walking a keyed bijection of [0, mask + 1), then a
// rotation by rot mod n that makes each position uniform over [0, n).
fn strat_permute(i_in: u32, n: u32, mask: u32, key: u32, rot: u32) -> u32 {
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
    var s = Sampler(pixel, index, seed, 0u, 0u, 0u, 0u, 0u);
    if index < total && total <= 16777216u {
        s.n = total;
        s.mask = select(0xffffffffu >> countLeadingZeros(total - 1u), 0u, total == 1u);
        var m = u32(sqrt(f32(total)));
        while m * m > total { m -= 1u; }
        while (m + 1u) * (m + 1u) <= total { m += 1u; }
        s.q = total / m;
        s.r = total - s.q * m;
    }
    return s;
}

// The current call's stratum (permuted index; 0 when falling back) in x and its jitter bits in
// y and z; advances the dimension.
fn strat_hashes(s: ptr<function, Sampler>) -> vec3<u32> {
    let d = (*s).dim;
    (*s).dim += 1u;
    let h = pcg4d(vec4<u32>((*s).pixel, (*s).index, d, (*s).seed));
    var t = 0u;
    if (*s).n > 0u {
        let key = pcg4d(vec4<u32>((*s).pixel, 0xffffffffu, d, (*s).seed));
        t = strat_permute((*s).index, (*s).n, (*s).mask, key.x, key.y);
    }
    return vec3<u32>(t, h.x, h.y);
}

fn sampler_next_2d(s: ptr<function, Sampler>) -> vec2<f32> {
    let h = strat_hashes(s);
    let n = (*s).n;
    if n == 0u {
        return vec2<f32>(u32_to_unit(h.y), u32_to_unit(h.z));
    }
    let t = h.x;
    let q = (*s).q;
    let r = (*s).r;
    let big = r * (q + 1u);
    let tall = t < big;
    let rows = select(q, q + 1u, tall);
    let t0 = select(t - big, t, tall);
    let cc = t0 / rows;
    let row = t0 - cc * rows;
    let c = select(r, 0u, tall) + cc;
    let x0 = c * q + min(c, r);
    return vec2<f32>(strat_unit(x0, x0 + rows, n, h.y), strat_unit(row, row + 1u, rows, h.z));
}

fn sampler_next_1d(s: ptr<function, Sampler>) -> f32 {
    let h = strat_hashes(s);
    let n = (*s).n;
    if n == 0u {
        return u32_to_unit(h.y);
    }
    let t = h.x;
    return strat_unit(t, t + 1u, n, h.y);
}
