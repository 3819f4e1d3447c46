//! Strategy `uniform` (`shaders/integrator/strategy/uniform.wgsl`).
//!
//! Uniform directions on the hemisphere, pdf 1 / 2π.

use super::StrategyInfo;

/// The descriptor (see [`StrategyInfo`]).
pub const STRATEGY: StrategyInfo = StrategyInfo {
    name: "uniform",
    help: "uniform directions on the hemisphere",
    wgsl: "integrator/strategy/uniform.wgsl",
    samples_lights: false,
    needs_rect_light: false,
    biased: false,
    max_lights: None,
    only_for: None,
};
