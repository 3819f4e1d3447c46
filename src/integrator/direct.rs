//! Direct lighting only (`shaders/integrator/direct.wgsl`): emission seen directly plus one
//! bounce of light arriving straight from the emitters at the first hit, by the chosen strategy.
//! Its expectation is the path tracer's at max depth 2.

use super::IntegratorInfo;

/// The descriptor (see [`IntegratorInfo`]).
pub const INTEGRATOR: IntegratorInfo = IntegratorInfo {
    name: "direct",
    help: "direct lighting at the first hit, by --strategy",
    wgsl: "integrator/direct.wgsl",
    fixed_strategy: None,
    needs_area_lights: true,
    all_lights: false,
    segments: false,
    any_bsdf: false,
};
