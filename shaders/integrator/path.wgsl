// ---------------------------------------------------------------------------------------------
// Unidirectional path tracer: the BSDF the kernel binds (interface pathlab::bsdf: Lambert or
// glTF metallic-roughness, src/bsdf/), emission, next-event estimation on area lights, punctual
// lights and the environment map, BSDF sampling, the two combined by multiple importance
// sampling with the power heuristic; paths that leave the scene see the environment (shader
// defs ENV, ENV_MAP; shaders/light/environment.wgsl); Russian roulette that keeps the estimate
// unbiased. The BSDF works in the local shading frame (onb of the shading normal, +Z up).
//
// Depth counts path segments (Mitsuba's convention): max_depth 1 shows emitters seen directly,
// 2 is direct lighting, D allows D − 1 bounces. Rust side: src/integrator/path.rs.
// ---------------------------------------------------------------------------------------------
#define_import_path pathlab::integrator

#import pathlab::render::common::{params, F32_MAX, MISS, max3, offset_ray, power_heuristic, onb}
#import pathlab::render::camera::camera_ray_dir
#import pathlab::render::scene::{shade_tris, materials}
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
#import pathlab::trace::trace_closest

fn estimate(px: vec2<u32>, s: ptr<function, Sampler>, rays: ptr<function, u32>) -> vec3<f32> {
    var origin = params.cam_pos;
    var dir = camera_ray_dir(px, sampler_next_2d(s));
    var throughput = vec3<f32>(1.0);
    var radiance = vec3<f32>(0.0);
    // Solid-angle pdf of the BSDF sample that made the current ray; 0 for the camera ray.
    var last_pdf = 0.0;

    for (var depth = 1u; depth <= params.max_depth; depth++) {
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
                radiance += throughput * env_radiance(dir) * w;
            }
#endif
            break;
        }
        let st = shade_tris[hit.tri];
        let mat = materials[st.material];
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
            radiance += throughput * surf.emission * w;
        }
        if depth == params.max_depth {
            break;
        }

        let m = BsdfParams(surf.base_color, surf.metallic, surf.roughness);
        // World → local is the transpose of the frame: v * frame.
        let shading = onb(ns);
        let wo_local = wo * shading;
        let p = origin + hit.t * dir;
        let x = offset_ray(p, ng);

        // Next-event estimation: a path of depth + 1 segments ending on a light.
        let u_light = vec4<f32>(sampler_next_2d(s), sampler_next_2d(s));
        if has_lights() {
            let ls = next_event(x, p, ns, ng, u_light, rays);
            if max3(ls.li) > 0.0 {
                let wi_local = ls.wi * shading;
                var w = 1.0;
                if ls.pdf > 0.0 {
                    w = power_heuristic(ls.pdf, bsdf_pdf(m, wo_local, wi_local));
                }
                radiance += throughput * bsdf_eval(m, wo_local, wi_local) * ls.li * w;
            }
        }

        // BSDF sampling; u.x (the lobe) is drawn only when the BSDF has several.
        var u_bsdf = vec3<f32>(0.0, sampler_next_2d(s));
        if BSDF_LOBES > 1u {
            u_bsdf.x = sampler_next_1d(s);
        }
        let b = bsdf_sample(m, wo_local, u_bsdf);
        if b.pdf <= 0.0 {
            break;
        }
        let wi = shading * b.wi;
        if dot(wi, ng) <= 0.0 {
            break;
        }
        last_pdf = b.pdf;
        throughput *= b.weight;

        // Russian roulette: continue with probability q and divide by it, so E[estimate] holds.
        // q = min(1, throughput) keeps the throughput at most 1, so every sample stays bounded;
        // a cap below 1 (q ≤ 0.95) makes it grow as (albedo / 0.95)^depth when the albedo is
        // above 0.95, and the variance grows without bound with depth (tests/stress.rs case 6).
        if params.rr_depth > 0u && depth >= params.rr_depth {
            let q = min(max3(throughput), 1.0);
            if sampler_next_1d(s) >= q {
                break;
            }
            throughput /= q;
        }
        origin = x;
        dir = wi;
    }
    return radiance;
}
