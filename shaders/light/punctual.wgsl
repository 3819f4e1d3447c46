// ---------------------------------------------------------------------------------------------
// KHR_lights_punctual lights (point, spot, directional), reached by next-event estimation only.
// Units, falloffs and the choice by power: src/light/punctual.rs (the Rust twin of `Punctual`).
// Compiled only with the shader def PUNCTUAL (a scene with punctual lights).
// ---------------------------------------------------------------------------------------------
#define_import_path pathlab::light::punctual

#import pathlab::render::common::{params, F32_MAX, LightSample}

const KIND_SPOT: u32 = 1u;
const KIND_DIRECTIONAL: u32 = 2u;

struct Punctual {
    position: vec3<f32>,
    kind: u32,
    // Unit direction the light points to (spot, directional).
    direction: vec3<f32>,
    // Range of the falloff window; 0 for none.
    range: f32,
    intensity: vec3<f32>,
    // Probability of being picked among the punctual lights.
    pmf: f32,
    angle_scale: f32,
    angle_offset: f32,
    // Alias method: keep this light when the second uniform is below `threshold`.
    threshold: f32,
    alias_index: u32,
}

@group(0) @binding(6) var<storage, read> punctual_lights: array<Punctual>;

// Light from one punctual light at surface point `p` (shadow rays start at `x`, the point offset
// off the surface: measuring the distance from there would brighten every point by the offset's
// share of it; normals on the arriving side), picked by
// power from two uniforms: the light sample with the light's irradiance-equivalent radiance
// divided by the chance of picking it (the punctual share times its pmf), density 0 (a delta
// light: nothing to weigh against).
fn direct_punctual(x: vec3<f32>, p: vec3<f32>, ns: vec3<f32>, ng: vec3<f32>, u: vec2<f32>) -> LightSample {
    let n = params.punctual_count;
    var i = min(u32(u.x * f32(n)), n - 1u);
    if u.y >= punctual_lights[i].threshold {
        i = punctual_lights[i].alias_index;
    }
    let l = punctual_lights[i];
    var none: LightSample;
    var wi = -l.direction;
    var e = l.intensity;
    // The shadow ray: to the light (t < 1 along d) or, for a directional light, to infinity.
    var d = wi;
    var t_max = F32_MAX;
    if l.kind != KIND_DIRECTIONAL {
        let to_light = l.position - p;
        let dist2 = dot(to_light, to_light);
        if !(dist2 > 0.0) {
            return none;
        }
        wi = to_light * inverseSqrt(dist2);
        d = l.position - x;
        e = e / dist2;
        if l.range > 0.0 {
            let q = dist2 * dist2 / (l.range * l.range * l.range * l.range);
            let w = clamp(1.0 - q, 0.0, 1.0);
            e = e * (w * w);
        }
        if l.kind == KIND_SPOT {
            let a = clamp(dot(l.direction, -wi) * l.angle_scale + l.angle_offset, 0.0, 1.0);
            e = e * (a * a);
        }
        t_max = 0.9999;
    }
    let cos_x = dot(ns, wi);
    if cos_x <= 0.0 || dot(ng, wi) <= 0.0 || max(e.x, max(e.y, e.z)) <= 0.0 {
        return none;
    }
    return LightSample(wi, 0.0, e / (params.punctual_prob * l.pmf), t_max, d);
}
