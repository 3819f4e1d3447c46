// ---------------------------------------------------------------------------------------------
// Unidirectional path tracer: the BSDF the kernel binds (interface pathlab::bsdf: Lambert or
// glTF metallic-roughness, src/bsdf/), emission, next-event estimation on area lights, punctual
// lights and the environment map, BSDF sampling, the two combined by multiple importance
// sampling with the power heuristic; paths that leave the scene see the environment (shader
// defs ENV, ENV_MAP; shaders/light/environment.wgsl); Russian roulette that keeps the estimate
// unbiased. The BSDF works in the local shading frame (onb of the shading normal, +Z up).
// Besides `estimate` it offers the path one segment at a time (PathState, path_begin,
// path_step), which the entry point uses to refill a lane whose path has ended.
//
// Depth counts path segments (Mitsuba's convention): max_depth 1 shows emitters seen directly,
// 2 is direct lighting, D allows D − 1 bounces. Rust side: src/integrator/path.rs.
// ---------------------------------------------------------------------------------------------
#define_import_path pathlab::integrator

#import pathlab::render::common::{params, F32_MAX, MISS, max3, offset_ray, power_heuristic, onb}
#import pathlab::render::camera::camera_ray_dir
#import pathlab::render::scene::material_at
#import pathlab::render::material::surface_at
#import pathlab::render::lights::{next_event, has_lights, light_pdf}
#ifdef ENV
#import pathlab::light::environment::env_radiance
#endif
#ifdef ENV_MAP
#import pathlab::light::environment::env_pdf
#endif
#import pathlab::sampler::{Sampler, sampler_next_1d, sampler_next_2d}
#import pathlab::bsdf::{BsdfParams, bsdf_eval, bsdf_pdf, bsdf_sample, BSDF_LOBES}
#import pathlab::trace::{trace_closest, hit_shade}

// The path's state between two segments: the entry point (render/entry.wgsl) runs paths
// segment by segment, so that a SIMD lane whose path has ended starts its pixel's next sample
// at once instead of idling until the longest path of its eight lanes ends.
struct PathState {
    origin: vec3<f32>,
    dir: vec3<f32>,
    throughput: vec3<f32>,
    radiance: vec3<f32>,
    // Solid-angle pdf of the BSDF sample that made the current ray; 0 for the camera ray.
    last_pdf: f32,
    // The segment the next step traces (1: the camera ray).
    depth: u32,
}

// A sample's path: its camera ray (the sampler's first two dimensions).
fn path_begin(px: vec2<u32>, s: ptr<function, Sampler>) -> PathState {
    return PathState(params.cam_pos, camera_ray_dir(px, sampler_next_2d(s)), vec3<f32>(1.0),
                     vec3<f32>(0.0), 0.0, 1u);
}

// Traces one segment of the path, adds what it finds to its radiance and prepares the next
// segment; returns whether the path goes on. It never runs past max_depth: a path starts at
// depth 1 (the host refuses max_depth 0) and the step at max_depth returns false.
fn path_step(p: ptr<function, PathState>, s: ptr<function, Sampler>, rays: ptr<function, u32>) -> bool {
    let depth = (*p).depth;
    let origin = (*p).origin;
    let dir = (*p).dir;
    let throughput = (*p).throughput;
    let last_pdf = (*p).last_pdf;
    *rays += 1u;
    let hit = trace_closest(origin, dir, F32_MAX);
    if hit.tri == MISS {
#ifdef ENV
        // The environment, weighted against its own sampling when that could have found
        // it; camera rays see it unless the background is off.
        if depth > 1u || params.env_background != 0u {
            var w = 1.0;
#ifdef ENV_MAP
            if last_pdf > 0.0 {
                w = power_heuristic(last_pdf, env_pdf(dir));
            }
#endif
            (*p).radiance += throughput * env_radiance(dir) * w;
        }
#endif
        return false;
    }
    let st = hit_shade(hit);
    let mat = material_at(st.material);
    let wo = -dir;
    let surf = surface_at(st, mat, hit, wo);
    let front = surf.frame.front;
    let ng = surf.frame.ng;
    let ns = surf.frame.ns;

    // Emission, weighted against light sampling when light sampling could have found it.
    if (front || mat.emission.w > 0.0) && max3(surf.emission) > 0.0 {
        var w = 1.0;
        if last_pdf > 0.0 && st.light_pmf > 0.0 {
            w = power_heuristic(last_pdf, light_pdf(st, hit.t, abs(dot(st.ng, wo))));
        }
        (*p).radiance += throughput * surf.emission * w;
    }
    if depth == params.max_depth {
        return false;
    }

    let m = BsdfParams(surf.base_color, surf.metallic, surf.roughness);
    // World → local is the transpose of the frame: v * frame.
    let shading = onb(ns);
    let wo_local = wo * shading;
    let x_hit = origin + hit.t * dir;
    let x = offset_ray(x_hit, ng);

    // Next-event estimation: a path of depth + 1 segments ending on a light.
    let u_light = vec4<f32>(sampler_next_2d(s), sampler_next_2d(s));
    if has_lights() {
        let ls = next_event(x, x_hit, ns, ng, u_light, rays);
        if max3(ls.li) > 0.0 {
            let wi_local = ls.wi * shading;
            var w = 1.0;
            if ls.pdf > 0.0 {
                w = power_heuristic(ls.pdf, bsdf_pdf(m, wo_local, wi_local));
            }
            (*p).radiance += throughput * bsdf_eval(m, wo_local, wi_local) * ls.li * w;
        }
    }

    // BSDF sampling; u.x (the lobe) is drawn only when the BSDF has several.
    var u_bsdf = vec3<f32>(0.0, sampler_next_2d(s));
    if BSDF_LOBES > 1u {
        u_bsdf.x = sampler_next_1d(s);
    }
    let b = bsdf_sample(m, wo_local, u_bsdf);
    if b.pdf <= 0.0 {
        return false;
    }
    let wi = shading * b.wi;
    if dot(wi, ng) <= 0.0 {
        return false;
    }
    var t = throughput * b.weight;

    // Russian roulette: continue with probability q and divide by it, so E[estimate] holds.
    // q = min(1, throughput) keeps the throughput at most 1, so every sample stays bounded;
    // a cap below 1 (q ≤ 0.95) makes it grow as (albedo / 0.95)^depth when the albedo is
    // above 0.95, and the variance grows without bound with depth (tests/stress.rs case 6).
    if params.rr_depth > 0u && depth >= params.rr_depth {
        let q = min(max3(t), 1.0);
        if sampler_next_1d(s) >= q {
            return false;
        }
        t /= q;
    }
    (*p).throughput = t;
    (*p).last_pdf = b.pdf;
    (*p).origin = x;
    (*p).dir = wi;
    (*p).depth = depth + 1u;
    return true;
}

fn estimate(px: vec2<u32>, s: ptr<function, Sampler>, rays: ptr<function, u32>) -> vec3<f32> {
    var p = path_begin(px, s);
    while path_step(&p, s, rays) {
    }
    return p.radiance;
}
