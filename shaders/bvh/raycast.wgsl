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

@compute @workgroup_size(64)
fn cast_main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if (i >= arrayLength(&cast_out)) {
        return;
    }
    let ray = cast_rays[i];
    let h = bvh_traverse(ray.origin, ray.dir, ray.t_min, ray.t_max, false);
    let a = bvh_traverse(ray.origin, ray.dir, ray.t_min, ray.t_max, true);
    cast_out[i] = cast_Out(h.t, h.tri, h.u, h.v, select(0u, 1u, a.tri != bvh_MISS));
}

// The same through the public interface, t in (0, t_max] (the rays' t_min is ignored).
@compute @workgroup_size(64)
fn cast_main_public(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if (i >= arrayLength(&cast_out)) {
        return;
    }
    let ray = cast_rays[i];
    let h = trace_closest(ray.origin, ray.dir, ray.t_max);
    let a = trace_any(ray.origin, ray.dir, ray.t_max);
    cast_out[i] = cast_Out(h.t, h.tri, h.u, h.v, select(0u, 1u, a));
}

// Closest hit only (any_hit left 0), for measuring traversal rates.
@compute @workgroup_size(64)
fn cast_closest(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if (i >= arrayLength(&cast_out)) {
        return;
    }
    let ray = cast_rays[i];
    let h = bvh_traverse(ray.origin, ray.dir, ray.t_min, ray.t_max, false);
    cast_out[i] = cast_Out(h.t, h.tri, h.u, h.v, 0u);
}

// Any hit only (the closest-hit fields report a miss), for measuring traversal rates.
@compute @workgroup_size(64)
fn cast_any(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if (i >= arrayLength(&cast_out)) {
        return;
    }
    let ray = cast_rays[i];
    let a = bvh_traverse(ray.origin, ray.dir, ray.t_min, ray.t_max, true);
    cast_out[i] = cast_Out(0.0, bvh_MISS, 0.0, 0.0, select(0u, 1u, a.tri != bvh_MISS));
}
