// ---------------------------------------------------------------------------------------------
// Sobol sampler: Owen-scrambled Sobol (0,2)-sequence, shuffled per call (Burley 2020,
// "Practical Hash-based Owen Scrambling", JCGT 9(4)).
//
// Each 2D call takes Sobol dimensions 0 (van der Corput: bit reversal of the index) and 1
// (Joe-Kuo d=2, s=1, a=0, m1=1: Pascal's matrix mod 2, a superset-xor transform of the index,
// bit-reversed); a 1D call takes dimension 0. Per call, pcg4d(pixel, tag, dim, seed) seeds a
// nested uniform scramble of the sample index (padding) and one Owen scramble per coordinate.
// Progressive: every prefix of 2^k samples is a (0,k,2)-net; `total` is unused. The Rust twin
// is src/sampler/sobol.rs.
// ---------------------------------------------------------------------------------------------
#define_import_path pathlab::sampler

#import pathlab::sampler::hash::{Stream, stream_key, u32_to_unit}

struct Sampler {
    stream: Stream,
}

// Laine-Karras-style hash of a bit-reversed value with Burley's constants: bits affect only
// higher bits, so reverse(sobol_lk(reverse(v), s)) is an Owen scramble of the fraction v.
fn sobol_lk(x_in: u32, seed: u32) -> u32 {
    var x = x_in + seed;
    x ^= x * 0x6c50b47cu;
    x ^= x * 0xb82f1e52u;
    x ^= x * 0xc7afe638u;
    x ^= x * 0x8d22f6e6u;
    return x;
}

fn sampler_start(pixel: u32, index: u32, seed: u32, total: u32) -> Sampler {
    return Sampler(Stream(pixel, index, seed, 0u));
}

// The call's seeds (x: index shuffle, y and z: coordinate scrambles) with the shuffled index in w.
fn sobol_seeds(s: ptr<function, Sampler>) -> vec4<u32> {
    // SOBOL_SEED_TAG: a shared def (sobol::SEED_TAG).
    var k = stream_key((*s).stream, #{SOBOL_SEED_TAG}u, (*s).stream.dim);
    (*s).stream.dim += 1u;
    k.w = reverseBits(sobol_lk(reverseBits((*s).stream.index), k.x));
    return k;
}

fn sampler_next_2d(s: ptr<function, Sampler>) -> vec2<f32> {
    let k = sobol_seeds(s);
    var z = k.w;
    z ^= (z & 0xaaaaaaaau) >> 1u;
    z ^= (z & 0xccccccccu) >> 2u;
    z ^= (z & 0xf0f0f0f0u) >> 4u;
    z ^= (z & 0xff00ff00u) >> 8u;
    z ^= (z & 0xffff0000u) >> 16u;
    let x = reverseBits(sobol_lk(k.w, k.y));
    let y = reverseBits(sobol_lk(z, k.z));
    return vec2<f32>(u32_to_unit(x), u32_to_unit(y));
}

fn sampler_next_1d(s: ptr<function, Sampler>) -> f32 {
    let k = sobol_seeds(s);
    return u32_to_unit(reverseBits(sobol_lk(k.w, k.y)));
}
