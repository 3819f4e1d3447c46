// ---------------------------------------------------------------------------------------------
// The render kernel's entry point (the root of every render kernel's composition). A workgroup
// covers 8 pixels of one row and 8 samples of each (wg.z picks which 8: samples 8 wg.z ..
// 8 wg.z + 7 of the dispatch, into the slice's own copy of the image), in one of two layouts:
// - One path per invocation (the default): the workgroup is 8 samples × 8 pixels, so the eight
//   SIMD lanes llvmpipe runs together are eight samples of one pixel (coherent camera rays); the
//   samples are summed in workgroup memory in a fixed order and one invocation per pixel adds
//   them to the accumulator.
// - REFILL (the path tracer, when its paths fit the loop bound below; KernelOptions::refill):
//   the workgroup is the 8 pixels, one invocation each, and each invocation takes its pixel's 8
//   samples segment by segment through the integrator's PathState, path_begin and path_step: a
//   lane whose path has ended starts its next sample in the same loop iteration, so no lane
//   idles until the longest path of the vector has ended (one path per invocation keeps lanes
//   40–50% busy in deep bounces; README "Where the time goes"). It adds its samples in sample
//   order and writes the sum once.
// llvmpipe ends a shader's loops after 65 535 iterations, counted over the whole invocation and
// silently: that is why the default layout traces exactly one path per invocation, and why the
// host picks REFILL only when 8 paths' worst-case loop iterations stay well below the bound.
//
// The integrator (`estimate`) and the sampler are interfaces: the kernel binds one file to each
// (render::kernel). Shader defs: COUNT_RAYS counts rays (for `pathlab bench`); NAN_EVERY = k > 0
// (tests only) makes every sample whose index is a multiple of k NaN, so that the catch below can
// be tested; PIXEL_MAJOR is the layout for passes of fewer samples per pixel than a workgroup
// has lanes (huge images at 1 spp): the 64 invocations are 64 pixels of a row, wg.z is the
// sample (and the slice), and each invocation adds its own sample, so no SIMD lane idles.
// ADAPTIVE (src/render/adaptive.rs) gives each pixel its own samples in a pass from `plan`; in
// the refill layout a workgroup's lanes then share the run's samples in chunks of eight
// (`lane_chunk`), so a lane whose pixel needs few samples takes a neighbour's instead of idling.
// ---------------------------------------------------------------------------------------------

#import pathlab::render::common::{params, params_buffer, luminance, all_finite}
#import pathlab::render::accumulate::{accumulate, counters}
#import pathlab::render::scene::load_materials
#ifdef REFILL
#import pathlab::sampler::{Sampler, sampler_start}
#import pathlab::integrator::{PathState, path_begin, path_step}
#else
#import pathlab::sampler::sampler_start
#import pathlab::integrator::estimate
#endif

const LANES: u32 = #{LANES}u;

#ifdef ADAPTIVE
// Per pixel: the index of its first sample in this pass, and how many it takes. A dispatch's
// `sample_base` is then its offset within the pass, so its sample k is the pixel's sample
// x + sample_base + k, taken when sample_base + k < y. The dispatch runs only the workgroups
// with samples left (`planned_workgroup`); entry i >= 1 of `groups` names a run of eight pixels
// (x | row << 16), entry 0 none (0xffffffff, whose x lies past any image's width).
@group(1) @binding(4) var<storage, read> plan: array<vec2<u32>>;
@group(1) @binding(5) var<storage, read> groups: array<u32>;

// Workgroup `id` of a planned dispatch as the workgroup of the full grid it stands for:
// (entry of `groups` as x + 65535 y, slice z). The dispatch is a list, not a grid, so that no
// workgroup is launched without samples (on llvmpipe an empty one costs about as much as a full
// one): the runs are listed most samples first, and of a dispatch of zd = spp / 8 slices the
// first `plan_full` runs take every slice (workgroup i: run 1 + i / zd, slice i % zd); then
// `plan_partial_count` entries from `plan_partial_first` each name a run that takes fewer and
// one of its slices (index | z << 16); workgroups past those take entry 0, which names none.
fn planned_workgroup(id: vec3<u32>) -> vec3<u32> {
    let i = id.x + 65535u * id.y;
    let zd = max((params.spp + LANES - 1u) / LANES, 1u);
    let full = params.plan_full * zd;
    var index = 0u;
    var z = 0u;
    if i < full {
        index = 1u + i / zd;
        z = i % zd;
    } else if i - full < params.plan_partial_count {
        let e = groups[params.plan_partial_first + i - full];
        index = e & 0xffffu;
        z = e >> 16u;
    }
    return vec3<u32>(index % 65535u, index / 65535u, z);
}
#endif

// A sample's value as the accumulator takes it (RGB and luminance). NaN and Inf never reach
// the image: such a sample is dropped (0) and counted.
fn sample_value(l: vec3<f32>, index: u32, pixel: u32) -> vec4<f32> {
    var v = vec4<f32>(l, luminance(l));
#ifdef NAN_EVERY
    if index % #{NAN_EVERY}u == 0u {
        v.x = bitcast<f32>(0x7fc00000u | (pixel & 1u));
    }
#endif
    if !all_finite(v) {
        v = vec4<f32>(0.0);
        atomicAdd(&counters[1], 1u);
    }
    return v;
}

// Pixel `lane` of the run of eight that workgroup `wg` covers (not in the pixel-major layout):
// with ADAPTIVE the run the workgroup list names, else run wg.x of row wg.y (rows start at
// `row_offset`: the preview runs a pass as tiles of rows; 0 otherwise).
fn run_pixel(wg: vec3<u32>, lane: u32) -> vec2<u32> {
#ifdef ADAPTIVE
    let g = groups[wg.x + 65535u * wg.y];
    return vec2<u32>((g & 0xffffu) * LANES + lane, g >> 16u);
#else
    return vec2<u32>(wg.x * LANES + lane, wg.y + params.row_offset);
#endif
}

// The pixel's samples in this dispatch: (index of the first, how many of the dispatch's offsets
// it takes): the whole dispatch, or with ADAPTIVE the pixel's plan.
fn sample_range(pixel: u32, in_image: bool) -> vec2<u32> {
#ifdef ADAPTIVE
    if in_image {
        let p = plan[pixel];
        let left = p.y - min(p.y, params.sample_base);
        return vec2<u32>(p.x + params.sample_base, min(params.spp, left));
    }
#endif
    return vec2<u32>(params.sample_base, params.spp);
}

#ifdef REFILL
#ifdef ADAPTIVE
// The chunk of a planned pass that `lane` of workgroup `wg` takes. A run's samples of the pass
// are listed in chunks of eight, round by round: chunk 0 of every pixel of the run that has
// samples, in pixel order, then chunk 1 of every pixel with more than eight, and so on (the
// last chunk of a pixel may be short). Lane `lane` of slice wg.z takes chunk sample_base +
// 8 wg.z + lane of that list, so a dispatch covers `spp` chunks of each run, and when every
// pixel takes the same count lane q takes pixel q's samples 8 wg.z .. 8 wg.z + 7 of the
// dispatch, as without a plan. Returns (pixel of the run, 8 when none; first sample; count).
fn lane_chunk(wg: vec3<u32>, lane: u32) -> vec3<u32> {
    var m: array<u32, 8>;
    var most = 0u;
    for (var q = 0u; q < LANES; q++) {
        let px = run_pixel(wg, q);
        m[q] = 0u;
        if px.x < params.width {
            m[q] = (plan[px.y * params.width + px.x].y + LANES - 1u) / LANES;
        }
        most = max(most, m[q]);
    }
    let k = params.sample_base + LANES * wg.z + lane;
    // F(c) = Σ_q min(m_q, c) chunks come before round c; the lane's round is the largest c
    // with F(c) <= k (F(most) is the run's chunk count).
    var lo = 0u;
    var hi = most;
    var before = 0u;
    var total = 0u;
    for (var q = 0u; q < LANES; q++) {
        total += m[q];
    }
    if k >= total {
        return vec3<u32>(LANES, 0u, 0u);
    }
    loop {
        if hi - lo <= 1u {
            break;
        }
        let mid = (lo + hi) / 2u;
        var f = 0u;
        for (var q = 0u; q < LANES; q++) {
            f += min(m[q], mid);
        }
        if f <= k {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    for (var q = 0u; q < LANES; q++) {
        before += min(m[q], lo);
    }
    // The (k - F(lo))-th pixel of the run with more than `lo` chunks.
    var r = k - before;
    var pick = LANES;
    for (var q = 0u; q < LANES; q++) {
        if m[q] > lo && pick == LANES {
            if r == 0u {
                pick = q;
            } else {
                r--;
            }
        }
    }
    let px = run_pixel(wg, pick);
    let p = plan[px.y * params.width + px.x];
    let skip = LANES * lo;
    return vec3<u32>(pick, p.x + skip, min(LANES, p.y - skip));
}

var<workgroup> lane_sum: array<vec4<f32>, 8>;
var<workgroup> lane_sq: array<vec4<f32>, 8>;
var<workgroup> lane_of: array<u32, 8>;
#endif

@compute @workgroup_size(8, 1, 1)
fn render(
    @builtin(workgroup_id) id: vec3<u32>,
    @builtin(local_invocation_id) lid: vec3<u32>,
) {
    params = params_buffer;
    load_materials();
#ifdef ADAPTIVE
    let wg = planned_workgroup(id);
#else
    let wg = id;
#endif
    // lid.x: the pixel within the run of eight; wg.z: the slice, which takes samples
    // 8 wg.z .. 8 wg.z + 7 of the dispatch into its own copy of the image. Rows start at
    // `row_offset` (the preview runs a pass as tiles of rows; 0 otherwise).
#ifdef ADAPTIVE
    // This invocation's samples, first + j for j < n: the chunk `lane_chunk` gives it.
    let chunk = lane_chunk(wg, lid.x);
    let px = run_pixel(wg, min(chunk.x, LANES - 1u));
    let pixel = px.y * params.width + px.x;
    let first = chunk.y;
    let n = chunk.z;
#else
    let px = run_pixel(wg, lid.x);
    let pixel = px.y * params.width + px.x;
    let in_image = px.x < params.width;
    let range = sample_range(pixel, in_image);
    let count = range.y;
    // This invocation's samples, first + j for j < n: samples 8 wg.z .. 8 wg.z + 7 of the range.
    let k0 = wg.z * LANES;
    let first = range.x + k0;
    var n = 0u;
    if in_image {
        n = min(LANES, count - min(count, k0));
    }
#endif
    var sum = vec4<f32>(0.0);
    var sq = vec4<f32>(0.0);
    var rays = 0u;
    var j = 0u;
    var live = false;
    var s: Sampler;
    var p: PathState;
    loop {
        if !live {
            if j >= n {
                break;
            }
            s = sampler_start(pixel, first + j, params.seed, params.total_spp);
            p = path_begin(px, &s);
        }
        live = path_step(&p, &s, &rays);
        if !live {
            let v = sample_value(p.radiance, first + j, pixel);
            sum += v;
            sq += v * v;
            j++;
        }
    }
#ifdef COUNT_RAYS
    atomicAdd(&counters[0], rays);
#endif
    // The slice by absolute sample index (see `slices` in common.wgsl); a whole pass starts at
    // a multiple of 8 × slices, so there it is wg.z.
    let slice = (params.sample_base / LANES + wg.z) % max(params.slices, 1u);
#ifdef ADAPTIVE
    // Lanes that took chunks of one pixel add up in lane order (the chunks' order); lane q
    // writes pixel q's sum.
    lane_sum[lid.x] = sum;
    lane_sq[lid.x] = sq;
    lane_of[lid.x] = chunk.x;
    workgroupBarrier();
    let own = run_pixel(wg, lid.x);
    var mine = false;
    var own_sum = vec4<f32>(0.0);
    var own_sq = vec4<f32>(0.0);
    for (var j = 0u; j < LANES; j++) {
        if lane_of[j] == lid.x {
            own_sum += lane_sum[j];
            own_sq += lane_sq[j];
            mine = true;
        }
    }
    if mine && own.x < params.width {
        accumulate(own.y * params.width + own.x + slice * params.width * params.height, own_sum, own_sq);
    }
#else
    if in_image {
        accumulate(pixel + slice * params.width * params.height, sum, sq);
    }
#endif
}
#else
var<workgroup> wg_sum: array<vec4<f32>, 64>;
var<workgroup> wg_sq: array<vec4<f32>, 64>;

@compute @workgroup_size(8, 8, 1)
fn render(
    @builtin(workgroup_id) id: vec3<u32>,
    @builtin(local_invocation_id) lid: vec3<u32>,
    @builtin(local_invocation_index) li: u32,
) {
    params = params_buffer;
    load_materials();
#ifdef ADAPTIVE
    let wg = planned_workgroup(id);
#else
    let wg = id;
#endif
    // lid.x: the sample lane, lid.y: the pixel within the run of eight; wg.z: the slice, which
    // takes samples 8 wg.z .. 8 wg.z + 7 of the dispatch into its own copy of the image. Rows
    // start at `row_offset` (the preview runs a pass as tiles of rows; 0 otherwise).
#ifdef PIXEL_MAJOR
    let px = vec2<u32>(wg.x * LANES * LANES + li, wg.y + params.row_offset);
    let k = wg.z;
#else
    let px = run_pixel(wg, lid.y);
    let k = wg.z * LANES + lid.x;
#endif
    let pixel = px.y * params.width + px.x;
    let in_image = px.x < params.width;
    var v = vec4<f32>(0.0);
    let range = sample_range(pixel, in_image);
    let first = range.x;
    let count = range.y;
    if in_image && k < count {
        var rays = 0u;
        var s = sampler_start(pixel, first + k, params.seed, params.total_spp);
        v = sample_value(estimate(px, &s, &rays), first + k, pixel);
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
#endif
