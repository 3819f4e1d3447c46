//! Strategy `cosine` (`shaders/integrator/strategy/cosine.wgsl`).
//!
//! Cosine-weighted directions, pdf cos θ / π.

use super::StrategyInfo;

/// The descriptor (see [`StrategyInfo`]).
pub const STRATEGY: StrategyInfo = StrategyInfo {
    name: "cosine",
    help: "cosine-weighted directions",
    wgsl: "integrator/strategy/cosine.wgsl",
    samples_lights: false,
    needs_rect_light: false,
    biased: false,
    max_lights: None,
    only_for: None,
};
