//! Strategy `mis-balance` (`shaders/integrator/strategy/mis_balance.wgsl`).
//!
//! Light-area and BSDF sampling combined by the balance heuristic.

use super::StrategyInfo;

/// The descriptor (see [`StrategyInfo`]).
pub const STRATEGY: StrategyInfo = StrategyInfo {
    name: "mis-balance",
    help: "light-area and BSDF sampling, balance heuristic",
    wgsl: "integrator/strategy/mis_balance.wgsl",
    samples_lights: true,
    needs_rect_light: false,
    biased: false,
    max_lights: None,
    only_for: None,
};
