// ---------------------------------------------------------------------------------------------
// Strategy light-area: a light triangle chosen by power, then a point uniform by its area
// (src/integrator/strategy/light_area.rs).
// ---------------------------------------------------------------------------------------------
#define_import_path pathlab::strategy

#import pathlab::integrator::incident::light_area_sample
#import pathlab::sampler::{Sampler, sampler_next_2d}

// One-sample estimate of ∫ f L_e V cos θ dω at x (offset), with shading normal `ns` and
// geometric normal `ng` on the side the camera ray arrived from.
fn incident(x: vec3<f32>, ns: vec3<f32>, ng: vec3<f32>, f: vec3<f32>, s: ptr<function, Sampler>, rays: ptr<function, u32>) -> vec3<f32> {
    let u = vec4<f32>(sampler_next_2d(s), sampler_next_2d(s));
    let l = light_area_sample(x, ns, ng, u, rays);
    return f * select(vec3<f32>(0.0), l.value, l.visible);
}
