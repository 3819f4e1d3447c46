// Ray-cast test kernel: one ray per invocation, closest and any hit, through the BVH traversal
// (src/bvh/gpu.rs binds pathlab::trace to traverse.wgsl).

#import pathlab::trace::{bvh_traverse, bvh_MISS, trace_closest, trace_any}

struct cast_Ray {
    origin: vec3<f32>,
    t_min: f32,
    dir: vec3<f32>,
    t_max: f32,
}

struct cast_Out {
    t: f32,
    tri: u32,
    u: f32,
    v: f32,
    any_hit: u32,
}

@group(0) @binding(2) var<storage, read> cast_rays: array<cast_Ray>;
@group(0) @binding(3) var<storage, read_write> cast_out: array<cast_Out>;

// One ray per invocation: its closest hit (shader def CAST_CLOSEST) and the any-hit answer
// (CAST_ANY), by the internal traversal with the ray's [t_min, t_max], or (CAST_PUBLIC) through
// `trace_closest` and `trace_any` with t in (0, t_max] (t_min ignored). What is not asked
// reports a miss. src/bvh/gpu.rs sets the defs from its `CastEntry`.
@compute @workgroup_size(64)
fn cast_main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if i >= arrayLength(&cast_out) {
        return;
    }
    let ray = cast_rays[i];
    var out = cast_Out(0.0, bvh_MISS, 0.0, 0.0, 0u);
#ifdef CAST_CLOSEST
#ifdef CAST_PUBLIC
    let h = trace_closest(ray.origin, ray.dir, ray.t_max);
#else
    let h = bvh_traverse(ray.origin, ray.dir, ray.t_min, ray.t_max, false);
#endif
    out = cast_Out(h.t, h.tri, h.u, h.v, 0u);
#endif
#ifdef CAST_ANY
#ifdef CAST_PUBLIC
    let a = trace_any(ray.origin, ray.dir, ray.t_max);
#else
    let a = bvh_traverse(ray.origin, ray.dir, ray.t_min, ray.t_max, true).tri != bvh_MISS;
#endif
    out.any_hit = select(0u, 1u, a);
#endif
    cast_out[i] = out;
}
