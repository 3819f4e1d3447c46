//! `KHR_lights_punctual` lights (point, spot, directional) as the kernels sample them; WGSL twin:
//! shaders/light/punctual.wgsl.
//!
//! ## Units, as the extension defines them
//! Point and spot intensities are luminous intensity in candela (lm/sr), a directional light's
//! is illuminance in lux (lm/m²), each times the linear colour. pathlab's radiance is in the same
//! photometric system as glTF's emission (nits, cd/m²), so no factor enters: a point light of
//! intensity I gives irradiance E = I cos θ / d² at distance d, a directional light E = I cos θ.
//!
//! ## Falloff
//! - Spot (the extension's reference code): with cd = cos(angle to the spot's axis),
//!   scale = 1 / max(0.001, cos(inner) − cos(outer)), offset = −cos(outer) · scale, the intensity
//!   is multiplied by clamp(cd · scale + offset, 0, 1)²: full inside the inner cone, zero outside
//!   the outer one.
//! - `range` (point and spot): the window the extension recommends,
//!   clamp(1 − (d / range)⁴, 0, 1)², on top of the inverse square law; no range: none.
//!
//! ## Sampling
//! Delta lights are reached by next-event estimation only (no BSDF sample can hit a point):
//! a light is picked by power with an alias table (point 4π·I, spot 2π(1 − cos θ_mid)·I with
//! θ_mid the mean of the cone angles, directional π r²·E over the scene's bounding sphere of
//! radius r; luminance), and its contribution is divided by that probability.

use crate::render::scene_data::alias_table;
use crate::scene::{luminance, PunctualKind, PunctualLight};
use bytemuck::{Pod, Zeroable};
use std::f64::consts::PI;

/// Kinds as the kernel reads them.
pub const KIND_POINT: u32 = 0;
pub const KIND_SPOT: u32 = 1;
pub const KIND_DIRECTIONAL: u32 = 2;

/// One punctual light for the kernels. Twin of `Punctual` in shaders/light/punctual.wgsl
/// (tests/layout.rs).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuPunctual {
    pub position: [f32; 3],
    pub kind: u32,
    /// Unit direction the light points to (spot, directional).
    pub direction: [f32; 3],
    /// Range of the falloff window; 0 for none.
    pub range: f32,
    /// Colour × intensity, in the uploaded radiance units (divided by the radiance scale).
    pub intensity: [f32; 3],
    /// Probability that sampling picks this light among the punctual lights.
    pub pmf: f32,
    /// Spot falloff: clamp(cd · angle_scale + angle_offset, 0, 1)².
    pub angle_scale: f32,
    pub angle_offset: f32,
    /// Alias method: keep this light when the second uniform is below `threshold`.
    pub threshold: f32,
    pub alias_index: u32,
}

/// The power pathlab picks a light by (luminance; `radius`: of the scene's bounding sphere).
pub fn power(light: &PunctualLight, radius: f32) -> f64 {
    let i = luminance(light.intensity).max(0.0) as f64;
    match light.kind {
        PunctualKind::Point => 4.0 * PI * i,
        PunctualKind::Spot {
            inner_cone_angle,
            outer_cone_angle,
        } => {
            let mid = 0.5 * (inner_cone_angle + outer_cone_angle) as f64;
            2.0 * PI * (1.0 - mid.cos()) * i
        }
        PunctualKind::Directional => PI * (radius as f64).powi(2) * i,
    }
}

/// The spot falloff's (scale, offset) from its cone angles (the extension's formula).
pub fn spot_scale_offset(inner: f32, outer: f32) -> (f32, f32) {
    let scale = 1.0 / (inner.cos() - outer.cos()).max(0.001);
    (scale, -outer.cos() * scale)
}

/// The kernels' table of `lights` (intensity divided by `radiance_scale`).
pub fn gpu_lights(lights: &[PunctualLight], radius: f32, radiance_scale: f64) -> Vec<GpuPunctual> {
    let weights: Vec<f64> = lights.iter().map(|l| power(l, radius)).collect();
    let (threshold, alias, pmf) = alias_table(&weights);
    lights
        .iter()
        .enumerate()
        .map(|(i, l)| {
            let (kind, (angle_scale, angle_offset)) = match l.kind {
                PunctualKind::Point => (KIND_POINT, (0.0, 1.0)),
                PunctualKind::Spot {
                    inner_cone_angle,
                    outer_cone_angle,
                } => (
                    KIND_SPOT,
                    spot_scale_offset(inner_cone_angle, outer_cone_angle),
                ),
                PunctualKind::Directional => (KIND_DIRECTIONAL, (0.0, 1.0)),
            };
            GpuPunctual {
                position: l.position.to_array(),
                kind,
                direction: l.direction.to_array(),
                range: l.range.unwrap_or(0.0),
                intensity: l
                    .intensity
                    .to_array()
                    .map(|c| (c as f64 / radiance_scale) as f32),
                pmf: pmf[i] as f32,
                angle_scale,
                angle_offset,
                threshold: threshold[i],
                alias_index: alias[i],
            }
        })
        .collect()
}
