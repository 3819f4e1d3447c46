// ---------------------------------------------------------------------------------------------
// Lambert's BRDF, interface pathlab::bsdf (see src/bsdf/mod.rs), twin of src/bsdf/lambert.rs:
// f = base_color / π in the local shading frame (normal +Z), sampled by the cosine-weighted
// hemisphere (Malley) from u.yz (u.x unused), density cos θi / π. The sample's weight
// f·cos/pdf is base_color exactly (cancelled in closed form). metallic and roughness are
// ignored. Nothing is reflected for wo.z <= 0 or wi.z <= 0.
// ---------------------------------------------------------------------------------------------
#define_import_path pathlab::bsdf

#import pathlab::render::common::INV_PI
#import pathlab::warp::warp_cosine_hemisphere

// A surface's parameters (32 bytes in storage: base_color at 0, metallic at 12, roughness at
// 16). base_color: linear RGB albedo; metallic, roughness: glTF factors (unused here).
struct BsdfParams {
    base_color: vec3<f32>,
    metallic: f32,
    roughness: f32,
}

// Lobes bsdf_sample chooses between: with one, u.x is unused and the integrator need not draw it.
const BSDF_LOBES: u32 = 1u;

// A sampled direction: weight = f·cos θi / pdf; pdf = 0 means no sample.
struct BsdfSample {
    wi: vec3<f32>,
    weight: vec3<f32>,
    pdf: f32,
}

// f(wo, wi)·cos θi.
fn bsdf_eval(m: BsdfParams, wo: vec3<f32>, wi: vec3<f32>) -> vec3<f32> {
    if wo.z <= 0.0 || wi.z <= 0.0 {
        return vec3<f32>(0.0);
    }
    return m.base_color * (wi.z * INV_PI);
}

// The solid-angle density of bsdf_sample.
fn bsdf_pdf(m: BsdfParams, wo: vec3<f32>, wi: vec3<f32>) -> f32 {
    if wo.z <= 0.0 || wi.z <= 0.0 {
        return 0.0;
    }
    return wi.z * INV_PI;
}

fn bsdf_sample(m: BsdfParams, wo: vec3<f32>, u: vec3<f32>) -> BsdfSample {
    var none: BsdfSample;
    if wo.z <= 0.0 {
        return none;
    }
    let wi = warp_cosine_hemisphere(u.yz);
    let pdf = wi.z * INV_PI;
    if pdf <= 0.0 {
        return none;
    }
    return BsdfSample(wi, m.base_color, pdf);
}
