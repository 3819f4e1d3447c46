// ---------------------------------------------------------------------------------------------
// Fixed sampler: one random sequence shared by every pixel (the lecture's "fixed random
// sequence", slide 12): the independent sampler's pcg4d hash with the pixel term held at 0, so
// every pixel sees the stream `independent` gives pixel 0. Errors are then perfectly correlated
// across pixels and show as structure instead of noise. Rust twin: src/sampler/fixed.rs.
// ---------------------------------------------------------------------------------------------
#define_import_path pathlab::sampler

#import pathlab::sampler::hash::{pcg4d, u32_to_unit}

struct Sampler {
    index: u32,
    dim: u32,
    seed: u32,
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
