// ---------------------------------------------------------------------------------------------
// The environment light: radiance from every direction that leaves the scene. Rust twin and
// conventions (Y up; u = (atan2(d.z, d.x) + rotation) / 2π, v = acos(d.y) / π from the top;
// nearest texel): src/light/environment.rs.
//
// Shader defs: ENV compiles the environment at all (a constant radiance, `params.env_radiance`,
// found by paths that leave the scene; cosine/BSDF sampling is already its importance
// sampling); ENV_MAP makes it an equirectangular map, importance-sampled for next-event
// estimation by an alias table over texels (p ∝ luminance · sin θ) with solid-angle density
// p · W · H / (2π² sin θ).
// ---------------------------------------------------------------------------------------------
#define_import_path pathlab::light::environment

#import pathlab::render::common::{params, PI}

#ifdef ENV_MAP
struct EnvTexel {
    radiance: vec3<f32>,
    // Probability that sampling picks this texel.
    pmf: f32,
    // Alias method: keep this texel when the second uniform is below `threshold`.
    threshold: f32,
    alias_index: u32,
    pad_a: u32,
    pad_b: u32,
}

@group(0) @binding(5) var<storage, read> env_texels: array<EnvTexel>;

// The texel that unit direction `d` sees.
fn env_texel(d: vec3<f32>) -> u32 {
    let w = params.env_width;
    let h = params.env_height;
    let theta = acos(clamp(d.y, -1.0, 1.0));
    let u = fract((atan2(d.z, d.x) + params.env_rotation) / (2.0 * PI));
    let v = theta / PI;
    let x = min(u32(u * f32(w)), w - 1u);
    let y = min(u32(v * f32(h)), h - 1u);
    return y * w + x;
}

// Solid-angle density with which next-event estimation samples `d`: the chance of choosing
// the environment over the area lights times the map's own density.
fn env_pdf(d: vec3<f32>) -> f32 {
    let sin_theta = sqrt(max(0.0, 1.0 - d.y * d.y));
    if sin_theta <= 0.0 {
        return 0.0;
    }
    let t = env_texels[env_texel(d)];
    let texels = f32(params.env_width) * f32(params.env_height);
    return params.env_light_prob * t.pmf * texels / (2.0 * PI * PI * sin_theta);
}

struct EnvSample {
    dir: vec3<f32>,
    radiance: vec3<f32>,
    // Solid-angle density of the map's sampling (without the choice of the environment); 0
    // means no sample.
    pdf: f32,
}

// A direction by the map's distribution from four uniforms: a texel by the alias table (two),
// a point inside it (two).
fn env_sample(u: vec4<f32>) -> EnvSample {
    let w = params.env_width;
    let h = params.env_height;
    let n = w * h;
    var i = min(u32(u.x * f32(n)), n - 1u);
    if u.y >= env_texels[i].threshold {
        i = env_texels[i].alias_index;
    }
    let t = env_texels[i];
    let uu = (f32(i % w) + u.z) / f32(w);
    let vv = (f32(i / w) + u.w) / f32(h);
    let theta = vv * PI;
    let phi = uu * 2.0 * PI - params.env_rotation;
    let s = sin(theta);
    let dir = vec3<f32>(s * cos(phi), cos(theta), s * sin(phi));
    // sin θ as env_pdf computes it from the direction, so both give the same density.
    let sin_theta = sqrt(max(0.0, 1.0 - dir.y * dir.y));
    var pdf = 0.0;
    if sin_theta > 0.0 {
        pdf = t.pmf * f32(n) / (2.0 * PI * PI * sin_theta);
    }
    return EnvSample(dir, t.radiance, pdf);
}
#endif

// Radiance arriving along `-d` from the environment, seen in unit direction `d`.
fn env_radiance(d: vec3<f32>) -> vec3<f32> {
#ifdef ENV_MAP
    return env_texels[env_texel(d)].radiance;
#else
    return params.env_radiance;
#endif
}
