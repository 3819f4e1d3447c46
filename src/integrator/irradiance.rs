//! Irradiance at the first hit (`shaders/integrator/irradiance.wgsl`), E(x) = ∫ L_e V cos θ dω:
//! light arriving straight from the emitters, by the chosen strategy; not the reflected radiance.

use super::IntegratorInfo;

/// The descriptor (see [`IntegratorInfo`]).
pub const INTEGRATOR: IntegratorInfo = IntegratorInfo {
    name: "irradiance",
    help: "the irradiance E(x) at the first hit, by --strategy",
    wgsl: "integrator/irradiance.wgsl",
    fixed_strategy: None,
    needs_area_lights: true,
    all_lights: false,
    segments: false,
    any_bsdf: false,
};
