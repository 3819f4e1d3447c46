//! Strategy `cv` (`shaders/integrator/strategy/cv.wgsl`).
//!
//! Control variate: the closed-form unoccluded irradiance of every light triangle (Lambert's
//! formula) plus a light-area estimate of the visible minus the unoccluded part. Irradiance only.

use super::StrategyInfo;
use crate::integrator::Integrator;

/// The descriptor (see [`StrategyInfo`]).
pub const STRATEGY: StrategyInfo = StrategyInfo {
    name: "cv",
    help: "control variate: Lambert's formula for the unoccluded irradiance plus light-area MC of the difference (irradiance only)",
    wgsl: "integrator/strategy/cv.wgsl",
    samples_lights: true,
    needs_rect_light: false,
    biased: false,
    max_lights: Some(64),
    only_for: Some((Integrator::Irradiance, "(control variate by Lambert's formula) estimates irradiance")),
};
