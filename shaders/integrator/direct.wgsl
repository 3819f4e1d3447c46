// ---------------------------------------------------------------------------------------------
// Direct lighting only: emission seen directly plus one bounce of light arriving straight from
// the emitters at the first hit (Lambertian: f = albedo / π), by the bound strategy (pathlab::strategy, shaders/integrator/strategy/).
// Its expectation is the path tracer's at max depth 2.
// Rust side: src/integrator/direct.rs.
// ---------------------------------------------------------------------------------------------
#define_import_path pathlab::integrator

#import pathlab::render::common::{params, F32_MAX, MISS, INV_PI, offset_ray}
#import pathlab::render::scene::{shade_tris, materials, surface_frame}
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
    let mat = materials[st.material];
    let frame = surface_frame(st, hit, -dir);
    let front = frame.front;
    let ng = frame.ng;
    let ns = frame.ns;
    var radiance = vec3<f32>(0.0);
    if front || mat.emission.w > 0.0 {
        radiance += mat.emission.xyz;
    }
    let x = offset_ray(params.cam_pos + hit.t * dir, ng);
    return radiance + incident(x, ns, ng, mat.base_color.xyz * INV_PI, s, rays);
}
