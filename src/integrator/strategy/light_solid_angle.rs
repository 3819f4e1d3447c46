//! Strategy `light-solid-angle` (`shaders/integrator/strategy/light_solid_angle.wgsl`).
//!
//! A light triangle chosen by power, then a direction uniform by its solid angle (Arvo 1995).

use super::StrategyInfo;

/// The descriptor (see [`StrategyInfo`]).
pub const STRATEGY: StrategyInfo = StrategyInfo {
    name: "light-solid-angle",
    help: "a light triangle by power, then a direction uniform by its solid angle (Arvo)",
    wgsl: "integrator/strategy/light_solid_angle.wgsl",
    samples_lights: true,
    needs_rect_light: false,
    biased: false,
    max_lights: None,
    only_for: None,
};
