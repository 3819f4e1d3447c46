//! Strategy `bsdf` (`shaders/integrator/strategy/bsdf.wgsl`).
//!
//! Directions from the BSDF's own sampling routine (cosine for Lambertian surfaces).

use super::StrategyInfo;

/// The descriptor (see [`StrategyInfo`]).
pub const STRATEGY: StrategyInfo = StrategyInfo {
    name: "bsdf",
    help: "the BSDF's own sampling (cosine for Lambertian surfaces)",
    wgsl: "integrator/strategy/bsdf.wgsl",
    samples_lights: false,
    needs_rect_light: false,
    biased: false,
    max_lights: None,
    only_for: None,
};
