// ---------------------------------------------------------------------------------------------
// Latin hypercube (N-rooks) sampler: every dimension stratified alone.
//
// Coordinate x = (pi(index) + jitter) / N with an independent permutation pi of [0, N) per
// (pixel, dimension, coordinate, seed), N = total: each interval of width 1/N holds exactly one
// sample in every dimension. Samples with total = 0, index >= total or total > 2^24 are the
// independent sampler's. The intervals and permutations are strata.wgsl's; the Rust twin is
// src/sampler/lhs.rs.
// ---------------------------------------------------------------------------------------------
#define_import_path pathlab::sampler

#import pathlab::sampler::hash::{Stream, stream_hash, stream_key, u32_to_unit}
#import pathlab::sampler::strata::{strata_unit, strata_mask, strata_permute, strata_1d, STRATA_KEY_TAG, STRATA_MAX_TOTAL}

struct Sampler {
    stream: Stream,
    n: u32,     // intervals; 0 when this sample falls back to independent
    mask: u32,  // permutation domain 2^b - 1 >= n - 1
}

fn sampler_start(pixel: u32, index: u32, seed: u32, total: u32) -> Sampler {
    var s = Sampler(Stream(pixel, index, seed, 0u), 0u, 0u);
    if index < total && total <= STRATA_MAX_TOTAL {
        s.n = total;
        s.mask = strata_mask(total);
    }
    return s;
}

// One stratified coordinate: interval pi(index) of n, jittered by j.
fn lhs_coord(s: ptr<function, Sampler>, key: u32, rot: u32, j: u32) -> f32 {
    let x = strata_permute((*s).stream.index, (*s).n, (*s).mask, key, rot);
    return strata_unit(x, x + 1u, (*s).n, j);
}

fn sampler_next_2d(s: ptr<function, Sampler>) -> vec2<f32> {
    let d = (*s).stream.dim;
    (*s).stream.dim += 1u;
    let h = stream_hash((*s).stream, d);
    if (*s).n == 0u {
        return vec2<f32>(u32_to_unit(h.x), u32_to_unit(h.y));
    }
    let key = stream_key((*s).stream, STRATA_KEY_TAG, d);
    return vec2<f32>(lhs_coord(s, key.x, key.z, h.x), lhs_coord(s, key.y, key.w, h.y));
}

// A 1D Latin hypercube is a stratification of [0, 1) (strata.wgsl).
fn sampler_next_1d(s: ptr<function, Sampler>) -> f32 {
    let d = (*s).stream.dim;
    (*s).stream.dim += 1u;
    return strata_1d((*s).stream, d, (*s).n, (*s).mask);
}
