//! Lambert's BRDF, the Rust twin of `shaders/bsdf/lambert.wgsl` (interface `pathlab::bsdf`):
//! f = base_color / π, sampled by the cosine-weighted hemisphere (Malley's method,
//! [`crate::warp::cosine_hemisphere`] of `u.yz`; `u.x` is unused), density cos θi / π. The
//! weight f·cos/pdf is base_color exactly: the quotient is cancelled in closed form, not
//! computed, so a kernel that binds this BSDF traces what the Lambert-only path kernel does
//! (`throughput *= albedo`).

use super::{BsdfInfo, BsdfParams, BsdfSample};
use crate::warp::cosine_hemisphere;
use glam::Vec3;
use std::f32::consts::FRAC_1_PI as INV_PI;

/// f(wo, wi)·cos θi = base_color · cos θi / π above the horizon (both sides), else 0.
pub fn eval(m: &BsdfParams, wo: Vec3, wi: Vec3) -> Vec3 {
    if wo.z <= 0.0 || wi.z <= 0.0 {
        return Vec3::ZERO;
    }
    m.base() * (wi.z * INV_PI)
}

/// cos θi / π above the horizon (both sides), else 0.
pub fn pdf(_m: &BsdfParams, wo: Vec3, wi: Vec3) -> f32 {
    if wo.z <= 0.0 || wi.z <= 0.0 {
        return 0.0;
    }
    wi.z * INV_PI
}

/// A cosine-weighted direction from `u[1], u[2]`; weight = base_color.
pub fn sample(m: &BsdfParams, wo: Vec3, u: [f32; 3]) -> BsdfSample {
    if wo.z <= 0.0 {
        return BsdfSample::NONE;
    }
    let wi = cosine_hemisphere([u[1], u[2]]);
    let pdf = wi.z * INV_PI;
    if pdf <= 0.0 {
        return BsdfSample::NONE;
    }
    BsdfSample {
        wi,
        weight: m.base(),
        pdf,
    }
}

/// Lambert's descriptor (see [`super::BsdfInfo`]).
pub const BSDF: BsdfInfo = BsdfInfo {
    name: "lambert",
    help: "ideal diffuse: base_color / π, cosine-sampled",
    wgsl: "bsdf/lambert.wgsl",
    eval,
    pdf,
    sample,
    alpha: |_| 1.0,
};
