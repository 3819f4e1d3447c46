// ---------------------------------------------------------------------------------------------
// Strategy light-rect: a point uniform by area on the scene's one rectangular light (params.rect_*),
// from a single 2D sample, so that stratifying the sample stratifies the rectangle
// (src/integrator/strategy/light_rect.rs).
// ---------------------------------------------------------------------------------------------
#define_import_path pathlab::strategy

#import pathlab::integrator::incident::rect_light_point
#import pathlab::sampler::{Sampler, sampler_next_2d}

// One-sample estimate of ∫ f L_e V cos θ dω at x (offset), with shading normal `ns` and
// geometric normal `ng` on the side the camera ray arrived from.
fn incident(x: vec3<f32>, ns: vec3<f32>, ng: vec3<f32>, f: vec3<f32>, s: ptr<function, Sampler>, rays: ptr<function, u32>) -> vec3<f32> {
    return f * rect_light_point(x, ns, ng, sampler_next_2d(s), rays);
}
