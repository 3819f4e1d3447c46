//! Strategy `light-centre` (`shaders/integrator/strategy/light_centre.wgsl`).
//!
//! Biased: one shadow ray to the centre of the scene's rectangular light, as if all its power
//! came from that point (L_e A cos θ_x cos θ_y / d²). Deterministic; exact only as the light
//! shrinks.

use super::StrategyInfo;

/// The descriptor (see [`StrategyInfo`]).
pub const STRATEGY: StrategyInfo = StrategyInfo {
    name: "light-centre",
    help: "BIASED: one shadow ray to the centre of the scene's rectangular light, as a point light",
    wgsl: "integrator/strategy/light_centre.wgsl",
    samples_lights: true,
    needs_rect_light: true,
    biased: true,
    max_lights: None,
    only_for: None,
};
