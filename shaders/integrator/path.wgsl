// ---------------------------------------------------------------------------------------------
// Unidirectional path tracer: Lambertian surfaces, emission, next-event estimation on area
// lights and the environment map, cosine (BSDF) sampling, combined by multiple importance
// sampling with the power heuristic; paths that leave the scene see the environment (shader
// defs ENV, ENV_MAP; shaders/light/environment.wgsl); Russian roulette that keeps the estimate
// unbiased.
//
// Depth counts path segments (Mitsuba's convention): max_depth 1 shows emitters seen directly,
// 2 is direct lighting, D allows D − 1 bounces. Rust side: src/integrator/path.rs.
// ---------------------------------------------------------------------------------------------
#define_import_path pathlab::integrator

#import pathlab::render::common::{params, F32_MAX, MISS, INV_PI, max3, offset_ray, power_heuristic, sample_cosine}
#import pathlab::render::camera::camera_ray_dir
#import pathlab::render::scene::{shade_tris, materials, surface_frame}
#import pathlab::render::lights::{next_event, has_lights, light_pdf}
#ifdef ENV
#import pathlab::light::environment::env_radiance
#endif
#ifdef ENV_MAP
#import pathlab::light::environment::env_pdf
#endif
#import pathlab::sampler::{Sampler, sampler_next_1d, sampler_next_2d}
#import pathlab::trace::trace_closest

fn estimate(px: vec2<u32>, s: ptr<function, Sampler>, rays: ptr<function, u32>) -> vec3<f32> {
    var origin = params.cam_pos;
    var dir = camera_ray_dir(px, sampler_next_2d(s));
    var throughput = vec3<f32>(1.0);
    var radiance = vec3<f32>(0.0);
    // Solid-angle pdf of the BSDF sample that made the current ray; 0 for the camera ray.
    var bsdf_pdf = 0.0;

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
                if bsdf_pdf > 0.0 {
                    w = power_heuristic(bsdf_pdf, env_pdf(dir));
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
        let frame = surface_frame(st, hit, wo);
        let front = frame.front;
        let ng = frame.ng;
        let ns = frame.ns;

        // Emission, weighted against light sampling when light sampling could have found it.
        if (front || mat.emission.w > 0.0) && max3(mat.emission.xyz) > 0.0 {
            var w = 1.0;
            if bsdf_pdf > 0.0 && st.light_pmf > 0.0 {
                w = power_heuristic(bsdf_pdf, light_pdf(st, hit.t, abs(dot(st.ng, wo))));
            }
            radiance += throughput * mat.emission.xyz * w;
        }
        if depth == params.max_depth {
            break;
        }

        let albedo = mat.base_color.xyz;
        let p = origin + hit.t * dir;
        let x = offset_ray(p, ng);

        // Next-event estimation: a path of depth + 1 segments ending on a light.
        let u_light = vec4<f32>(sampler_next_2d(s), sampler_next_2d(s));
        if has_lights() {
            radiance += throughput * albedo * next_event(x, p, ns, ng, u_light, rays);
        }

        // BSDF sampling: f cos / pdf = (ρ/π) cos / (cos/π) = ρ.
        let wi = sample_cosine(ns, sampler_next_2d(s));
        let cos_i = dot(wi, ns);
        if cos_i <= 0.0 || dot(wi, ng) <= 0.0 {
            break;
        }
        bsdf_pdf = cos_i * INV_PI;
        throughput *= albedo;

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
