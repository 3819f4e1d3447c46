// ---------------------------------------------------------------------------------------------
// Direct lighting only: emission seen directly plus one bounce of light arriving straight from
// the emitters at the first hit (Lambertian: f = albedo / π), by the bound
// strategy (pathlab::strategy, shaders/integrator/strategy/).
// Its expectation is the path tracer's at max depth 2.
// Rust side: src/integrator/direct.rs.
// ---------------------------------------------------------------------------------------------
#define_import_path pathlab::integrator

#import pathlab::render::common::INV_PI
#import pathlab::render::scene::material_at
#import pathlab::integrator::first_hit::first_hit
#import pathlab::sampler::Sampler
#import pathlab::strategy::incident

fn estimate(px: vec2<u32>, s: ptr<function, Sampler>, rays: ptr<function, u32>) -> vec3<f32> {
    let h = first_hit(px, s, rays);
    if !h.found {
        return vec3<f32>(0.0);
    }
    let mat = material_at(h.st.material);
    var radiance = vec3<f32>(0.0);
    if h.frame.front || mat.emission.w > 0.0 {
        radiance += mat.emission.xyz;
    }
    return radiance + incident(h.x, h.frame.ns, h.frame.ng, mat.base_color.xyz * INV_PI, s, rays);
}
