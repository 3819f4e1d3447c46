// ---------------------------------------------------------------------------------------------
// The render kernel's entry point (the root of every render kernel's composition). A workgroup
// is 8 pixels of one row × 8 samples each: the eight SIMD lanes llvmpipe runs together are eight
// samples of one pixel (coherent camera rays), and each invocation traces exactly one path. That
// bound matters: llvmpipe ends a shader loop after 65 535 iterations counted over the whole
// invocation, so an invocation that looped over many samples would silently lose paths. The
// eight samples are summed in workgroup memory, in a fixed order (deterministic), and one
// invocation per pixel adds them to the accumulator.
//
// The integrator (`estimate`) and the sampler are interfaces: the kernel binds one file to each
// (render::kernel). Shader defs: COUNT_RAYS counts rays (for `pathlab bench`); NAN_EVERY = k > 0
// (tests only) makes every sample whose index is a multiple of k NaN, so that the catch below can
// be tested; PIXEL_MAJOR is the layout for passes of fewer samples per pixel than a workgroup
// has lanes (huge images at 1 spp): the 64 invocations are 64 pixels of a row, wg.z is the
// sample (and the slice), and each invocation adds its own sample, so no SIMD lane idles.
// ADAPTIVE (src/render/adaptive.rs) gives each pixel its own samples in a pass from `plan`.
// ---------------------------------------------------------------------------------------------

#import pathlab::render::common::{params, luminance, all_finite}
#import pathlab::render::accumulate::{accumulate, counters}
#import pathlab::sampler::sampler_start
#import pathlab::integrator::estimate

const LANES: u32 = #{LANES}u;

#ifdef ADAPTIVE
// Per pixel: the index of its first sample in this pass, and how many it takes. A dispatch's
// `sample_base` is then its offset within the pass, so its sample k is the pixel's sample
// x + sample_base + k, taken when sample_base + k < y. The dispatch runs only the workgroups
// with samples left: workgroup i (wg.x + 65535 wg.y) is the eight pixels `groups[i]` names
// (x | row << 16); the list ends in 0xffffffff, whose x lies past any image's width.
@group(1) @binding(4) var<storage, read> plan: array<vec2<u32>>;
@group(1) @binding(5) var<storage, read> groups: array<u32>;
#endif

var<workgroup> wg_sum: array<vec4<f32>, 64>;
var<workgroup> wg_sq: array<vec4<f32>, 64>;

@compute @workgroup_size(8, 8, 1)
fn render(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(local_invocation_id) lid: vec3<u32>,
    @builtin(local_invocation_index) li: u32,
) {
    // lid.x: the sample lane, lid.y: the pixel within the run of eight; wg.z: the slice, which
    // takes samples 8 wg.z .. 8 wg.z + 7 of the dispatch into its own copy of the image. Rows
    // start at `row_offset` (the preview runs a pass as tiles of rows; 0 otherwise).
#ifdef PIXEL_MAJOR
    let px = vec2<u32>(wg.x * LANES * LANES + li, wg.y + params.row_offset);
    let k = wg.z;
#else
#ifdef ADAPTIVE
    let g = groups[wg.x + 65535u * wg.y];
    let px = vec2<u32>((g & 0xffffu) * LANES + lid.y, g >> 16u);
#else
    let px = vec2<u32>(wg.x * LANES + lid.y, wg.y + params.row_offset);
#endif
    let k = wg.z * LANES + lid.x;
#endif
    let pixel = px.y * params.width + px.x;
    let in_image = px.x < params.width;
    var v = vec4<f32>(0.0);
    var first = params.sample_base;
    var count = params.spp;
#ifdef ADAPTIVE
    if in_image {
        let p = plan[pixel];
        first = p.x + params.sample_base;
        count = min(params.spp, p.y - min(p.y, params.sample_base));
    }
#endif
    if in_image && k < count {
        var rays = 0u;
        var s = sampler_start(pixel, first + k, params.seed, params.total_spp);
        let l = estimate(px, &s, &rays);
        v = vec4<f32>(l, luminance(l));
#ifdef NAN_EVERY
        if (first + k) % #{NAN_EVERY}u == 0u {
            v.x = bitcast<f32>(0x7fc00000u | (pixel & 1u));
        }
#endif
        // NaN and Inf never reach the image: such a sample is dropped and counted.
        if !all_finite(v) {
            v = vec4<f32>(0.0);
            atomicAdd(&counters[1], 1u);
        }
#ifdef COUNT_RAYS
        atomicAdd(&counters[0], rays);
#endif
    }
    // The slice by absolute sample index (see `slices` in common.wgsl); a whole pass starts at
    // a multiple of 8 × slices, so there it is wg.z.
#ifdef PIXEL_MAJOR
    let slice = wg.z;
    let entry = pixel + slice * params.width * params.height;
    if in_image {
        accumulate(entry, v, v * v);
    }
#else
    let slice = (params.sample_base / LANES + wg.z) % max(params.slices, 1u);
    let entry = pixel + slice * params.width * params.height;
    wg_sum[li] = v;
    wg_sq[li] = v * v;
    workgroupBarrier();
    if lid.x == 0u && in_image {
        var sum = vec4<f32>(0.0);
        var sq = vec4<f32>(0.0);
        for (var j = 0u; j < LANES; j++) {
            sum += wg_sum[li + j];
            sq += wg_sq[li + j];
        }
        accumulate(entry, sum, sq);
    }
#endif
}
