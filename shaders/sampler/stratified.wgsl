// ---------------------------------------------------------------------------------------------
// Stratified sampler: jittered strata for every dimension pair, shuffled across pairs.
//
// N = total strata, laid out as in strata.wgsl. Sample `index` goes to stratum
// permute(index, N, keys(pixel, dim, seed)) and is jittered inside it; a 1D call uses N
// intervals of [0, 1). Samples with total = 0, index >= total or total > 2^24 are the
// independent sampler's. The Rust twin is src/sampler/stratified.rs.
// ---------------------------------------------------------------------------------------------
#define_import_path pathlab::sampler

#import pathlab::sampler::hash::{Stream, stream_hash, stream_key, u32_to_unit}
#import pathlab::sampler::strata::{strata_unit, strata_mask, strata_permute, strata_columns, stratum_cell, strata_1d, STRATA_KEY_TAG, STRATA_MAX_TOTAL}

struct Sampler {
    stream: Stream,
    n: u32,     // strata; 0 when this sample falls back to independent
    mask: u32,  // permutation domain 2^b - 1 >= n - 1
    q: u32,     // strata per short column
    r: u32,     // tall columns (q + 1 strata)
}

fn sampler_start(pixel: u32, index: u32, seed: u32, total: u32) -> Sampler {
    var s = Sampler(Stream(pixel, index, seed, 0u), 0u, 0u, 0u, 0u);
    if index < total && total <= STRATA_MAX_TOTAL {
        s.n = total;
        s.mask = strata_mask(total);
        let qr = strata_columns(total);
        s.q = qr.x;
        s.r = qr.y;
    }
    return s;
}

// The current call's stratum (permuted index; 0 when falling back) in x and its jitter bits in
// y and z; advances the dimension.
fn strat_hashes(s: ptr<function, Sampler>) -> vec3<u32> {
    let d = (*s).stream.dim;
    (*s).stream.dim += 1u;
    let h = stream_hash((*s).stream, d);
    var t = 0u;
    if (*s).n > 0u {
        let key = stream_key((*s).stream, STRATA_KEY_TAG, d);
        t = strata_permute((*s).stream.index, (*s).n, (*s).mask, key.x, key.y);
    }
    return vec3<u32>(t, h.x, h.y);
}

fn sampler_next_2d(s: ptr<function, Sampler>) -> vec2<f32> {
    let h = strat_hashes(s);
    let n = (*s).n;
    if n == 0u {
        return vec2<f32>(u32_to_unit(h.y), u32_to_unit(h.z));
    }
    let cell = stratum_cell(h.x, (*s).q, (*s).r);
    let x0 = cell.x;
    let rows = cell.y;
    let row = cell.z;
    return vec2<f32>(strata_unit(x0, x0 + rows, n, h.y), strata_unit(row, row + 1u, rows, h.z));
}

fn sampler_next_1d(s: ptr<function, Sampler>) -> f32 {
    let d = (*s).stream.dim;
    (*s).stream.dim += 1u;
    return strata_1d((*s).stream, d, (*s).n, (*s).mask);
}
