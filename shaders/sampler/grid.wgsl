// ---------------------------------------------------------------------------------------------
// Grid sampler: the centres of the stratified sampler's N strata, no jitter, no shuffle. Sample
// `index` is the centre of stratum `index` in every dimension and every pixel, whatever the
// seed: a deterministic quadrature rule (midpoint rule over the strata), biased, with perfectly
// correlated dimensions. Strata: m = floor(sqrt(N)) columns, N = q*m + r, the first r columns
// q + 1 strata high (see stratified.wgsl). A centre is ceil((2a + w) 2^24 / 2N) 2^-24, exact in
// integers, so it needs 2N <= 2^24. Samples with total = 0, index >= total or total > 2^23 are
// the independent sampler's. Rust twin: src/sampler/grid.rs.
// ---------------------------------------------------------------------------------------------

struct Sampler {
    pixel: u32,
    index: u32,
    seed: u32,
    dim: u32,
    // Centre of this sample's stratum, or -1 when it falls back to independent.
    centre: vec2<f32>,
    centre_1d: f32,
}

fn sampler_start(pixel: u32, index: u32, seed: u32, total: u32) -> Sampler {
    var s = Sampler(pixel, index, seed, 0u, vec2<f32>(-1.0), -1.0);
    if index < total && total <= 8388608u {
        var m = u32(sqrt(f32(total)));
        while m * m > total { m -= 1u; }
        while (m + 1u) * (m + 1u) <= total { m += 1u; }
        let q = total / m;
        let r = total - q * m;
        let big = r * (q + 1u);
        let tall = index < big;
        let rows = select(q, q + 1u, tall);
        let t0 = select(index - big, index, tall);
        let cc = t0 / rows;
        let row = t0 - cc * rows;
        let c = select(r, 0u, tall) + cc;
        let x0 = c * q + min(c, r);
        s.centre = vec2<f32>(
            f32(unit_bound(2u * x0 + rows, 2u * total)) * 5.9604645e-8,
            f32(unit_bound(2u * row + 1u, 2u * rows)) * 5.9604645e-8,
        );
        s.centre_1d = f32(unit_bound(2u * index + 1u, 2u * total)) * 5.9604645e-8;
    }
    return s;
}

fn sampler_next_2d(s: ptr<function, Sampler>) -> vec2<f32> {
    let d = (*s).dim;
    (*s).dim += 1u;
    if (*s).centre.x >= 0.0 {
        return (*s).centre;
    }
    let h = pcg4d(vec4<u32>((*s).pixel, (*s).index, d, (*s).seed));
    return vec2<f32>(u32_to_unit(h.x), u32_to_unit(h.y));
}

fn sampler_next_1d(s: ptr<function, Sampler>) -> f32 {
    let d = (*s).dim;
    (*s).dim += 1u;
    if (*s).centre_1d >= 0.0 {
        return (*s).centre_1d;
    }
    return u32_to_unit(pcg4d(vec4<u32>((*s).pixel, (*s).index, d, (*s).seed)).x);
}
