//! Strategy `mis-power` (`shaders/integrator/strategy/mis_power.wgsl`).
//!
//! Light-area and BSDF sampling combined by the power heuristic (β = 2); the default.

use super::StrategyInfo;

/// The descriptor (see [`StrategyInfo`]).
pub const STRATEGY: StrategyInfo = StrategyInfo {
    name: "mis-power",
    help: "light-area and BSDF sampling, power heuristic (the default)",
    wgsl: "integrator/strategy/mis_power.wgsl",
    samples_lights: true,
    needs_rect_light: false,
    biased: false,
    max_lights: None,
    only_for: None,
};
