// ---------------------------------------------------------------------------------------------
// Strategy uniform: directions uniform on the hemisphere, pdf 1 / 2π (src/integrator/strategy/uniform.rs).
// ---------------------------------------------------------------------------------------------
#define_import_path pathlab::strategy

#import pathlab::render::common::{INV_PI, onb}
#import pathlab::integrator::incident::directional
#import pathlab::sampler::{Sampler, sampler_next_2d}
#import pathlab::warp::warp_uniform_hemisphere

// One-sample estimate of ∫ f L_e V cos θ dω at x (offset), with shading normal `ns` and
// geometric normal `ng` on the side the camera ray arrived from.
fn incident(x: vec3<f32>, ns: vec3<f32>, ng: vec3<f32>, f: vec3<f32>, s: ptr<function, Sampler>, rays: ptr<function, u32>) -> vec3<f32> {
    let wi = onb(ns) * warp_uniform_hemisphere(sampler_next_2d(s));
    return f * directional(x, ns, ng, wi, 0.5 * INV_PI, rays);
}
