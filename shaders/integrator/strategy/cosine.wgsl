// ---------------------------------------------------------------------------------------------
// Strategy cosine: cosine-weighted directions, pdf cos θ / π (src/integrator/strategy/cosine.rs).
// ---------------------------------------------------------------------------------------------
#define_import_path pathlab::strategy

#import pathlab::render::common::{INV_PI, onb}
#import pathlab::integrator::incident::directional
#import pathlab::sampler::{Sampler, sampler_next_2d}
#import pathlab::warp::warp_cosine_hemisphere

// One-sample estimate of ∫ f L_e V cos θ dω at x (offset), with shading normal `ns` and
// geometric normal `ng` on the side the camera ray arrived from.
fn incident(x: vec3<f32>, ns: vec3<f32>, ng: vec3<f32>, f: vec3<f32>, s: ptr<function, Sampler>, rays: ptr<function, u32>) -> vec3<f32> {
    let wi = onb(ns) * warp_cosine_hemisphere(sampler_next_2d(s));
    return f * directional(x, ns, ng, wi, max(dot(wi, ns), 0.0) * INV_PI, rays);
}
