// ---------------------------------------------------------------------------------------------
// Independent sampler: a counter-based hash, so no per-pixel state is stored between passes.
//
// Every random number is a pure function of (pixel, sample index, dimension, seed), hashed with
// pcg4d (Jarzynski & Olano 2020, "Hash Functions for GPU Rendering"). The Rust twin in
// src/sampler/independent.rs computes the same bits.
//
// Sampler interface (every sampler file in shaders/sampler/ provides it, under the import path
// pathlab::sampler):
//   sampler_start(pixel, index, seed, total) -> Sampler   (total: planned samples per pixel)
//   sampler_next_1d(&s) -> f32,  sampler_next_2d(&s) -> vec2<f32>   (each call: a new dimension)
// ---------------------------------------------------------------------------------------------
#define_import_path pathlab::sampler

#import pathlab::sampler::hash::{Stream, stream_hash, u32_to_unit}

struct Sampler {
    stream: Stream,
}

fn sampler_start(pixel: u32, index: u32, seed: u32, total: u32) -> Sampler {
    return Sampler(Stream(pixel, index, seed, 0u));
}

fn sampler_next_2d(s: ptr<function, Sampler>) -> vec2<f32> {
    let h = stream_hash((*s).stream, (*s).stream.dim);
    (*s).stream.dim += 1u;
    return vec2<f32>(u32_to_unit(h.x), u32_to_unit(h.y));
}

fn sampler_next_1d(s: ptr<function, Sampler>) -> f32 {
    return sampler_next_2d(s).x;
}
