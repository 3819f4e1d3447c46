//! Strategy `light-rect` (`shaders/integrator/strategy/light_rect.wgsl`).
//!
//! A point uniform by area on the scene's one rectangular light (a parallelogram of two emissive
//! triangles), from a single 2D sample: stratifying that sample stratifies the rectangle itself
//! (light-area picks a triangle first, so its strata are not the rectangle's).

use super::StrategyInfo;

/// The descriptor (see [`StrategyInfo`]).
pub const STRATEGY: StrategyInfo = StrategyInfo {
    name: "light-rect",
    help: "a point uniform on the scene's one rectangular light, from one 2D sample",
    wgsl: "integrator/strategy/light_rect.wgsl",
    samples_lights: true,
    needs_rect_light: true,
    biased: false,
    max_lights: None,
    only_for: None,
};
