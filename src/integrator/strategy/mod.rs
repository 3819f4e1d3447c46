//! How the direct-lighting and irradiance integrators sample the integral over incident
//! directions (`--strategy`). A strategy is two files at mirrored paths,
//! `src/integrator/strategy/NAME.rs` (its descriptor `STRATEGY`) and
//! `shaders/integrator/strategy/NAME.wgsl` (the module implementing the interface
//! `pathlab::strategy`: `incident(x, ns, ng, f, &sampler, &rays)`, a one-sample estimate of
//! ∫ f L_e V cos θ dω), plus one line in the registry below. What several strategies share is in
//! `shaders/integrator/incident.wgsl`.

pub mod bsdf;
pub mod cosine;
pub mod cv;
pub mod light_area;
pub mod light_centre;
pub mod light_rect;
pub mod light_solid_angle;
pub mod mis_balance;
pub mod mis_power;
pub mod uniform;

use super::Integrator;

/// What a strategy is: its descriptor, defined in its own file.
pub struct StrategyInfo {
    pub name: &'static str,
    pub help: &'static str,
    /// Its WGSL module under `shaders/`: implements the interface `pathlab::strategy`.
    pub wgsl: &'static str,
    /// Whether it samples the light table (and so needs emissive triangles).
    pub samples_lights: bool,
    /// Whether it samples the scene's one rectangular light (see [`crate::scene::RectLight`]).
    pub needs_rect_light: bool,
    /// Whether its expectation differs from the integral it estimates.
    pub biased: bool,
    /// `Some(n)`: it visits every light triangle per sample, so it supports at most `n` of them.
    pub max_lights: Option<usize>,
    /// `Some((integrator, why))`: it serves only that integrator, for this reason.
    pub only_for: Option<(Integrator, &'static str)>,
}

crate::registry! {
    /// How the integral over incident directions is sampled: the strategy registry.
    pub enum Strategy: StrategyInfo, "strategy" {
        Uniform => uniform::STRATEGY,
        Cosine => cosine::STRATEGY,
        Bsdf => bsdf::STRATEGY,
        LightArea => light_area::STRATEGY,
        LightSolidAngle => light_solid_angle::STRATEGY,
        MisBalance => mis_balance::STRATEGY,
        #[default]
        MisPower => mis_power::STRATEGY,
        Cv => cv::STRATEGY,
        LightRect => light_rect::STRATEGY,
        LightCentre => light_centre::STRATEGY,
    }
}

impl Strategy {
    /// See [`StrategyInfo::needs_rect_light`].
    pub fn needs_rect_light(&self) -> bool {
        self.info().needs_rect_light
    }

    /// See [`StrategyInfo::biased`].
    pub fn biased(&self) -> bool {
        self.info().biased
    }

    /// See [`StrategyInfo::samples_lights`].
    pub fn samples_lights(&self) -> bool {
        self.info().samples_lights
    }
}
