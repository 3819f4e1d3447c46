//! Strategy `light-area` (`shaders/integrator/strategy/light_area.wgsl`).
//!
//! A light triangle chosen by power, then a point uniform by its area.

use super::StrategyInfo;

/// The descriptor (see [`StrategyInfo`]).
pub const STRATEGY: StrategyInfo = StrategyInfo {
    name: "light-area",
    help: "a light triangle by power, then a point uniform by area",
    wgsl: "integrator/strategy/light_area.wgsl",
    samples_lights: true,
    needs_rect_light: false,
    biased: false,
    max_lights: None,
    only_for: None,
};
