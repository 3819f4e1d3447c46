// ---------------------------------------------------------------------------------------------
// Fixed sampler: one random sequence shared by every pixel (the lecture's "fixed random
// sequence", slide 12): the independent sampler's pcg4d hash with the pixel term held at 0, so
// every pixel sees the stream `independent` gives pixel 0. Errors are then perfectly correlated
// across pixels and show as structure instead of noise. Rust twin: src/sampler/fixed.rs.
// ---------------------------------------------------------------------------------------------

struct Sampler {
    index: u32,
    dim: u32,
    seed: u32,
}

// pcg4d (Jarzynski & Olano 2020) and u32_to_unit: the same as independent.wgsl's.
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

fn u32_to_unit(x: u32) -> f32 {
    return f32(x >> 8u) * 5.9604645e-8;
}

fn sampler_start(pixel: u32, index: u32, seed: u32, total: u32) -> Sampler {
    return Sampler(index, 0u, seed);
}

fn sampler_next_2d(s: ptr<function, Sampler>) -> vec2<f32> {
    let h = pcg4d(vec4<u32>(0u, (*s).index, (*s).dim, (*s).seed));
    (*s).dim += 1u;
    return vec2<f32>(u32_to_unit(h.x), u32_to_unit(h.y));
}

fn sampler_next_1d(s: ptr<function, Sampler>) -> f32 {
    return sampler_next_2d(s).x;
}
