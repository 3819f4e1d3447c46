// ---------------------------------------------------------------------------------------------
// Strategy light-centre (BIASED): one shadow ray to the centre of the scene's rectangular light, as
// if all its power came from that point (src/integrator/strategy/light_centre.rs).
// ---------------------------------------------------------------------------------------------
#define_import_path pathlab::strategy

#import pathlab::integrator::incident::rect_light_point
#import pathlab::sampler::Sampler

// One-sample estimate of ∫ f L_e V cos θ dω at x (offset), with shading normal `ns` and
// geometric normal `ng` on the side the camera ray arrived from.
fn incident(x: vec3<f32>, ns: vec3<f32>, ng: vec3<f32>, f: vec3<f32>, s: ptr<function, Sampler>, rays: ptr<function, u32>) -> vec3<f32> {
    return f * rect_light_point(x, ns, ng, vec2<f32>(0.5), rays);
}
