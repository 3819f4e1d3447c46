// ---------------------------------------------------------------------------------------------
// Grid sampler: the centres of the stratified sampler's N strata, no jitter, no shuffle. Sample
// `index` is the centre of stratum `index` in every dimension and every pixel, whatever the
// seed: a deterministic quadrature rule (midpoint rule over the strata), biased, with perfectly
// correlated dimensions. Strata: m = floor(sqrt(N)) columns, N = q*m + r, the first r columns
// q + 1 strata high (strata.wgsl). A centre is ceil((2a + w) 2^24 / 2N) 2^-24, exact in
// integers, so it needs 2N <= 2^24. Samples with total = 0, index >= total or total > 2^23 are
// the independent sampler's. Rust twin: src/sampler/grid.rs.
// ---------------------------------------------------------------------------------------------
#define_import_path pathlab::sampler

#import pathlab::sampler::hash::{Stream, stream_hash, u32_to_unit, unit_bound}
#import pathlab::sampler::strata::{strata_columns, stratum_cell}

struct Sampler {
    stream: Stream,
    // Centre of this sample's stratum, or -1 when it falls back to independent.
    centre: vec2<f32>,
    centre_1d: f32,
}

fn sampler_start(pixel: u32, index: u32, seed: u32, total: u32) -> Sampler {
    var s = Sampler(Stream(pixel, index, seed, 0u), vec2<f32>(-1.0), -1.0);
    // GRID_MAX_TOTAL: a shared def (grid::MAX_TOTAL).
    if index < total && total <= #{GRID_MAX_TOTAL}u {
        let qr = strata_columns(total);
        let cell = stratum_cell(index, qr.x, qr.y);
        let x0 = cell.x;
        let rows = cell.y;
        let row = cell.z;
        s.centre = vec2<f32>(
            f32(unit_bound(2u * x0 + rows, 2u * total)) * 5.9604645e-8,
            f32(unit_bound(2u * row + 1u, 2u * rows)) * 5.9604645e-8,
        );
        s.centre_1d = f32(unit_bound(2u * index + 1u, 2u * total)) * 5.9604645e-8;
    }
    return s;
}

fn sampler_next_2d(s: ptr<function, Sampler>) -> vec2<f32> {
    let d = (*s).stream.dim;
    (*s).stream.dim += 1u;
    if (*s).centre.x >= 0.0 {
        return (*s).centre;
    }
    let h = stream_hash((*s).stream, d);
    return vec2<f32>(u32_to_unit(h.x), u32_to_unit(h.y));
}

fn sampler_next_1d(s: ptr<function, Sampler>) -> f32 {
    let d = (*s).stream.dim;
    (*s).stream.dim += 1u;
    if (*s).centre_1d >= 0.0 {
        return (*s).centre_1d;
    }
    return u32_to_unit(stream_hash((*s).stream, d).x);
}
