// ---------------------------------------------------------------------------------------------
// Irradiance at the first hit, E(x) = ∫ L_e V cos θ dω (light arriving straight from the
// emitters; not the reflected radiance), by the bound strategy (pathlab::strategy, shaders/integrator/strategy/) with f = 1.
// Rust side: src/integrator/irradiance.rs.
// ---------------------------------------------------------------------------------------------
#define_import_path pathlab::integrator

#import pathlab::integrator::first_hit::first_hit
#import pathlab::sampler::Sampler
#import pathlab::strategy::incident

fn estimate(px: vec2<u32>, s: ptr<function, Sampler>, rays: ptr<function, u32>) -> vec3<f32> {
    let h = first_hit(px, s, rays);
    if !h.found {
        return vec3<f32>(0.0);
    }
    return incident(h.x, h.frame.ns, h.frame.ng, vec3<f32>(1.0), s, rays);
}
