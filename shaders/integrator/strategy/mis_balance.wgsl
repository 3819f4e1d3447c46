// ---------------------------------------------------------------------------------------------
// Strategy mis-balance: light-area and BSDF sampling combined by the balance heuristic
// (src/integrator/strategy/mis_balance.rs).
// ---------------------------------------------------------------------------------------------
#define_import_path pathlab::strategy

#import pathlab::integrator::incident::mis_incident
#import pathlab::sampler::Sampler

// One-sample estimate of ∫ f L_e V cos θ dω at x (offset), with shading normal `ns` and
// geometric normal `ng` on the side the camera ray arrived from.
fn incident(x: vec3<f32>, ns: vec3<f32>, ng: vec3<f32>, f: vec3<f32>, s: ptr<function, Sampler>, rays: ptr<function, u32>) -> vec3<f32> {
    return mis_incident(x, ns, ng, f, s, rays, true);
}
