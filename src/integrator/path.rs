//! The unidirectional path tracer (`shaders/integrator/path.wgsl`): Lambertian surfaces,
//! emission, next-event estimation on area lights, cosine BSDF sampling, combined by multiple
//! importance sampling with the power heuristic, and Russian roulette.

use super::IntegratorInfo;

/// The descriptor (see [`IntegratorInfo`]).
pub const INTEGRATOR: IntegratorInfo = IntegratorInfo {
    name: "path",
    help: "full path tracing (next-event estimation and BSDF sampling, power-heuristic MIS)",
    wgsl: "integrator/path.wgsl",
    fixed_strategy: Some("always combines light and BSDF sampling with the power heuristic"),
    needs_area_lights: false,
    all_lights: true,
    segments: true,
    any_bsdf: true,
};
