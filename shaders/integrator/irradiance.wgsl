// ---------------------------------------------------------------------------------------------
// Irradiance at the first hit, E(x) = ∫ L_e V cos θ dω (light arriving straight from the
// emitters; not the reflected radiance), by the bound strategy (pathlab::strategy, shaders/integrator/strategy/) with f = 1.
// Rust side: src/integrator/irradiance.rs.
// ---------------------------------------------------------------------------------------------
#define_import_path pathlab::integrator

#import pathlab::render::common::{params, F32_MAX, MISS, offset_ray}
#import pathlab::render::scene::{shade_tris, surface_frame}
#import pathlab::render::camera::camera_ray_dir
#import pathlab::sampler::{Sampler, sampler_next_2d}
#import pathlab::strategy::incident
#import pathlab::trace::trace_closest

fn estimate(px: vec2<u32>, s: ptr<function, Sampler>, rays: ptr<function, u32>) -> vec3<f32> {
    let dir = camera_ray_dir(px, sampler_next_2d(s));
    *rays += 1u;
    let hit = trace_closest(params.cam_pos, dir, F32_MAX);
    if hit.tri == MISS {
        return vec3<f32>(0.0);
    }
    let st = shade_tris[hit.tri];
    let frame = surface_frame(st, hit, -dir);
    let front = frame.front;
    let ng = frame.ng;
    let ns = frame.ns;
    let x = offset_ray(params.cam_pos + hit.t * dir, ng);
    return incident(x, ns, ng, vec3<f32>(1.0), s, rays);
}
