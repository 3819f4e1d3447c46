// ---------------------------------------------------------------------------------------------
// Strategy bsdf: directions from the BSDF's own sampling routine (cosine for Lambertian
// surfaces; src/integrator/strategy/bsdf.rs).
// ---------------------------------------------------------------------------------------------
#define_import_path pathlab::strategy

#import pathlab::integrator::incident::{directional, bsdf_sample}
#import pathlab::sampler::{Sampler, sampler_next_2d}

// One-sample estimate of ∫ f L_e V cos θ dω at x (offset), with shading normal `ns` and
// geometric normal `ng` on the side the camera ray arrived from.
fn incident(x: vec3<f32>, ns: vec3<f32>, ng: vec3<f32>, f: vec3<f32>, s: ptr<function, Sampler>, rays: ptr<function, u32>) -> vec3<f32> {
    let b = bsdf_sample(ns, sampler_next_2d(s));
    return f * directional(x, ns, ng, b.wi, b.pdf, rays);
}
