// ---------------------------------------------------------------------------------------------
// The render kernel's entry point. A workgroup is 8 pixels of one row × 8 samples each: the
// eight SIMD lanes llvmpipe runs together are eight samples of one pixel (coherent camera rays),
// and each invocation traces exactly one path. That bound matters: llvmpipe ends a shader loop
// after 65 535 iterations counted over the whole invocation, so an invocation that looped over
// many samples would silently lose paths. The eight samples are summed in workgroup memory, in
// a fixed order (deterministic), and one invocation per pixel adds them to the accumulator.
// ---------------------------------------------------------------------------------------------

// Whether to count rays (for `pathlab bench`); rendering leaves it off.
override COUNT_RAYS: bool = false;
// Tests only: when > 0, every sample whose index is a multiple of it is made NaN, so that the
// catch below can be tested; 0 removes the code.
override NAN_EVERY: u32 = 0u;
// Pixel-major layout, for passes of fewer samples per pixel than a workgroup has lanes (huge
// images at 1 spp): the 64 invocations are 64 pixels of a row, wg.z is the sample (and the
// slice), and each invocation adds its own sample, so no SIMD lane idles.
override PIXEL_MAJOR: bool = false;

const LANES: u32 = 8u;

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
    var px = vec2<u32>(wg.x * LANES + lid.y, wg.y + params.row_offset);
    var k = wg.z * LANES + lid.x;
    if PIXEL_MAJOR {
        px = vec2<u32>(wg.x * LANES * LANES + li, wg.y + params.row_offset);
        k = wg.z;
    }
    let pixel = px.y * params.width + px.x;
    let in_image = px.x < params.width;
    var v = vec4<f32>(0.0);
    if in_image && k < params.spp {
        var rays = 0u;
        var s = sampler_start(pixel, params.sample_base + k, params.seed, params.total_spp);
        let l = estimate(px, &s, &rays);
        v = vec4<f32>(l, luminance(l));
        if NAN_EVERY > 0u && (params.sample_base + k) % max(NAN_EVERY, 1u) == 0u {
            v.x = bitcast<f32>(0x7fc00000u | (pixel & 1u));
        }
        // NaN and Inf never reach the image: such a sample is dropped and counted.
        if !all_finite(v) {
            v = vec4<f32>(0.0);
            atomicAdd(&counters[1], 1u);
        }
        if COUNT_RAYS {
            atomicAdd(&counters[0], rays);
        }
    }
    // The slice by absolute sample index (see `slices` in common.wgsl); a whole pass starts at
    // a multiple of 8 × slices, so there it is wg.z.
    var slice = (params.sample_base / LANES + wg.z) % max(params.slices, 1u);
    if PIXEL_MAJOR {
        slice = wg.z;
    }
    let entry = pixel + slice * params.width * params.height;
    if PIXEL_MAJOR {
        if in_image {
            accumulate(entry, v, v * v);
        }
    } else {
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
    }
}
