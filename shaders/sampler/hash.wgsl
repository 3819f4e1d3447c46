// ---------------------------------------------------------------------------------------------
// What every sampler shares: the hash, the float conversion, the stratum bounds.
//
// pcg4d (Jarzynski & Olano 2020, "Hash Functions for GPU Rendering"): the counter-based hash all
// samplers draw their random bits from; its Rust twin is `sampler::independent::pcg4d`.
// ---------------------------------------------------------------------------------------------
#define_import_path pathlab::sampler::hash

fn pcg4d(v_in: vec4<u32>) -> vec4<u32> {
    var v = v_in * 1664525u + 1013904223u;
    v.x += v.y * v.w;
    v.y += v.z * v.x;
    v.z += v.x * v.y;
    v.w += v.y * v.z;
    v = v ^ (v >> vec4<u32>(16u));
    v.x += v.y * v.w;
    v.y += v.z * v.x;
    v.z += v.x * v.y;
    v.w += v.y * v.z;
    return v;
}

// Top 24 bits to a float in [0, 1): exact, and never 1.0.
fn u32_to_unit(x: u32) -> f32 {
    return f32(x >> 8u) * 5.9604645e-8;
}

// ceil(a 2^24 / n) for a <= n <= 2^24: a float estimate corrected in exact wrapping integers
// (the stratum bounds of the stratified, lhs and grid samplers, in units of 2^-24).
fn unit_bound(a: u32, n: u32) -> u32 {
    var b = u32(f32(a) * (16777216.0 / f32(n)));
    let ni = i32(n);
    var d = bitcast<i32>(b * n - (a << 24u));
    while d < 0 { b += 1u; d += ni; }
    while d >= ni { b -= 1u; d -= ni; }
    return b;
}

// Where a sample's numbers come from, the state every sampler keeps: the pixel, the sample
// index, the seed, and the number of the next call (its dimension).
struct Stream {
    pixel: u32,
    index: u32,
    seed: u32,
    dim: u32,
}

// The random bits of call `d`: pcg4d(pixel, index, d, seed).
fn stream_hash(st: Stream, d: u32) -> vec4<u32> {
    return pcg4d(vec4<u32>(st.pixel, st.index, d, st.seed));
}

// Bits of call `d` that are the same for every sample of the pixel (keys, scrambles), told
// apart by `tag`: pcg4d(pixel, tag, d, seed).
fn stream_key(st: Stream, tag: u32, d: u32) -> vec4<u32> {
    return pcg4d(vec4<u32>(st.pixel, tag, d, st.seed));
}
