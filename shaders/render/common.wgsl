// ---------------------------------------------------------------------------------------------
// Shared declarations of the render kernels: per-pass parameters and small math helpers.
// The Rust twin of `Params` is `render::kernel::Params`; tests/layout.rs checks they agree.
// ---------------------------------------------------------------------------------------------
#define_import_path pathlab::render::common

const PI: f32 = 3.14159265358979;
const INV_PI: f32 = 0.318309886183791;
const MISS: u32 = 0xffffffffu;
const F32_MAX: f32 = 3.40282347e38;

struct Params {
    cam_pos: vec3<f32>,
    tan_half_fov: f32,
    cam_forward: vec3<f32>,
    aspect: f32,
    cam_right: vec3<f32>,
    max_depth: u32,
    cam_up: vec3<f32>,
    // Path depth (in segments) from which Russian roulette may end a path; 0 turns it off.
    rr_depth: u32,
    width: u32,
    height: u32,
    // Samples per pixel in this pass, and the index of the pass's first sample.
    spp: u32,
    sample_base: u32,
    seed: u32,
    light_count: u32,
    // Size of the scene's bounding box: the floor of the ray-offset scale.
    scene_scale: f32,
    // Samples per pixel the whole render plans (for samplers that stratify over them).
    total_spp: u32,
    // The scene's one rectangular light (light-rect and light-centre strategies; zero when the
    // scene has none): corner, edges, area, emitting side's unit normal, radiance.
    rect_corner: vec3<f32>,
    rect_area: f32,
    rect_edge_u: vec3<f32>,
    rect_two_sided: u32,
    rect_edge_v: vec3<f32>,
    rect_pad_a: u32,
    rect_normal: vec3<f32>,
    rect_pad_b: u32,
    rect_emission: vec3<f32>,
    rect_pad_c: u32,
    // First image row of the dispatch: the preview runs a pass as tiles of rows; 0 otherwise.
    row_offset: u32,
    // Copies of the image in the accumulators: samples 8j..8j+7 (absolute index) go to copy
    // j mod slices, so a pass split into tiles or smaller dispatches sums as a whole one does.
    slices: u32,
    // The environment (shaders/light/environment.wgsl): the map's size in texels, the constant
    // radiance (without a map), the map's turn about +Y in radians, the probability that
    // next-event estimation picks the map over the area lights, and whether camera rays see it.
    env_width: u32,
    env_height: u32,
    env_radiance: vec3<f32>,
    env_rotation: f32,
    env_light_prob: f32,
    env_background: u32,
    // Punctual lights (shaders/light/punctual.wgsl) and the probability that next-event
    // estimation picks them.
    punctual_count: u32,
    punctual_prob: f32,
    // A planned (adaptive) dispatch's workgroup list (`planned_workgroup` in
    // shaders/render/entry.wgsl): the runs that take every slice of the dispatch, then the first
    // entry and the number of entries that name a run and one slice each.
    plan_full: u32,
    plan_partial_first: u32,
    plan_partial_count: u32,
    plan_pad: u32,
}

// The parameters of a dispatch, in a storage buffer rather than a uniform one: lavapipe inlines
// the values of a uniform buffer that steer the shader's control flow (loop bounds, branches)
// into the shader and makes a new variant of it whenever they change, which the parameters do
// at every dispatch (sample_base, spp). Even with Mesa's shader cache that cost 4-10 ms per
// dispatch (8x8 pixels, 8 spp: 4.8-7.9 ms a pass for the Cornell box's kernel, 0.3-0.4 ms with
// this binding), which passes of small images and adaptive sampling paid (README "Every branch
// runs").
@group(1) @binding(0) var<storage, read> params_buffer: Params;
// The parameters as the kernel reads them: a private copy that each entry point makes first
// (`params = params_buffer;`). On llvmpipe a load inside the kernel's loops is an emulated
// per-lane gather, where a private copy lives in registers.
var<private> params: Params;

// One light sample of next-event estimation (shaders/render/lights.wgsl): the unit direction
// `wi` to the light; `li`, the radiance arriving along it divided by the density of having
// drawn it (the choice of the light included), zero when the shadow ray is blocked or there is
// no sample; `pdf`, that density in solid angle for multiple importance sampling, 0 for a delta
// light (a punctual one), which BSDF sampling can never find. The integrator multiplies by
// f·cos and weighs against the BSDF's own density. `shadow` and `shadow_t`: the shadow ray
// from the shading point (direction, not necessarily unit, and its end), which next-event
// estimation traces once for whichever light was picked (one shadow-ray call site per kernel:
// lavapipe inlines the whole traversal at each).
struct LightSample {
    wi: vec3<f32>,
    pdf: f32,
    li: vec3<f32>,
    shadow_t: f32,
    shadow: vec3<f32>,
}

fn max3(v: vec3<f32>) -> f32 {
    return max(v.x, max(v.y, v.z));
}

fn luminance(c: vec3<f32>) -> f32 {
    return dot(c, vec3<f32>(0.2126, 0.7152, 0.0722));
}

// True when every component is finite (no NaN, no ±Inf), by the exponent bits so that no
// compiler can fold the test away.
fn all_finite(v: vec4<f32>) -> bool {
    let e = bitcast<vec4<u32>>(v) & vec4<u32>(0x7f800000u);
    return all(e != vec4<u32>(0x7f800000u));
}

// Moves a surface point off its surface along the normal `n` (pointing to the side the new ray
// leaves from), by a margin relative to the point's magnitude (the rounding error of
// origin + t·dir grows with it) and never below a fraction of the scene's size.
fn offset_ray(p: vec3<f32>, n: vec3<f32>) -> vec3<f32> {
    let e = max(max3(abs(p)), params.scene_scale) * 3.0e-5;
    return p + n * e;
}

// An orthonormal basis around unit `n` (Duff et al. 2017, "Building an Orthonormal Basis,
// Revisited"); returns the tangent pair.
fn onb(n: vec3<f32>) -> mat3x3<f32> {
    let s = select(-1.0, 1.0, n.z >= 0.0);
    let a = -1.0 / (s + n.z);
    let b = n.x * n.y * a;
    let t = vec3<f32>(1.0 + s * n.x * n.x * a, s * b, -s * n.x);
    let bt = vec3<f32>(b, s + n.y * n.y * a, -n.y);
    return mat3x3<f32>(t, bt, n);
}

// Cosine-weighted direction about unit `n`, pdf cos θ / π (Malley's method).
fn sample_cosine(n: vec3<f32>, u: vec2<f32>) -> vec3<f32> {
    let r = sqrt(u.x);
    let phi = 2.0 * PI * u.y;
    let z = sqrt(max(0.0, 1.0 - u.x));
    return onb(n) * vec3<f32>(r * cos(phi), r * sin(phi), z);
}

// Power heuristic (β = 2) weight of a strategy with pdf `a` against one with pdf `b`.
fn power_heuristic(a: f32, b: f32) -> f32 {
    let a2 = a * a;
    let b2 = b * b;
    return select(0.0, a2 / (a2 + b2), a2 > 0.0);
}
