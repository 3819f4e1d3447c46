// ---------------------------------------------------------------------------------------------
// Warps from the unit square, twins of src/warp.rs (same formulas, same order, f32): uniform and
// cosine hemispheres (local frame, normal +Z), triangles by area, spherical triangles by solid
// angle (Arvo 1995).
// ---------------------------------------------------------------------------------------------
#define_import_path pathlab::warp

#import pathlab::render::common::PI

// Uniform direction on z ≥ 0, density 1 / 2π.
fn warp_uniform_hemisphere(u: vec2<f32>) -> vec3<f32> {
    let z = u.x;
    let r = sqrt(max(1.0 - z * z, 0.0));
    let phi = 2.0 * PI * u.y;
    return vec3<f32>(r * cos(phi), r * sin(phi), z);
}

// Cosine-weighted direction on z ≥ 0 (Malley), density cos θ / π.
fn warp_cosine_hemisphere(u: vec2<f32>) -> vec3<f32> {
    let r = sqrt(u.x);
    let phi = 2.0 * PI * u.y;
    let z = sqrt(max(1.0 - u.x, 0.0));
    return vec3<f32>(r * cos(phi), r * sin(phi), z);
}

// A uniform point of the triangle (p0, p0 + e1, p0 + e2) by area, density 1 / A.
fn warp_uniform_triangle(u: vec2<f32>, p0: vec3<f32>, e1: vec3<f32>, e2: vec3<f32>) -> vec3<f32> {
    let su = sqrt(u.x);
    return p0 + e1 * (su * (1.0 - u.y)) + e2 * (su * u.y);
}

fn warp_safe_normalize(v: vec3<f32>) -> vec3<f32> {
    let l = length(v);
    return select(vec3<f32>(0.0), v / l, l > 0.0);
}

// Solid angle of the spherical triangle of unit vectors a, b, c (Van Oosterom & Strackee).
fn warp_spherical_triangle_solid_angle(a: vec3<f32>, b: vec3<f32>, c: vec3<f32>) -> f32 {
    let num = abs(dot(a, cross(b, c)));
    let den = 1.0 + dot(a, b) + dot(b, c) + dot(c, a);
    return 2.0 * atan2(num, den);
}

// A direction uniform by solid angle in the spherical triangle of unit vectors a, b, c (Arvo):
// xyz the direction, w the solid angle Ω (density 1 / Ω); w = 0 for a degenerate triangle.
// The angle α at a enters through its cosine and sine only (no inverse trigonometry).
fn warp_spherical_triangle(u: vec2<f32>, a: vec3<f32>, b: vec3<f32>, c: vec3<f32>) -> vec4<f32> {
    let area = warp_spherical_triangle_solid_angle(a, b, c);
    let n_ab = warp_safe_normalize(cross(a, b));
    let n_ac = warp_safe_normalize(cross(a, c));
    let cos_alpha = clamp(dot(n_ab, n_ac), -1.0, 1.0);
    let sin_alpha = length(cross(n_ab, n_ac));
    if !(area > 0.0) || !(sin_alpha > 0.0) {
        return vec4<f32>(0.0);
    }
    let area_hat = u.x * area;
    let sa = sin(area_hat);
    let ca = cos(area_hat);
    let s = sa * cos_alpha - ca * sin_alpha;
    let t = ca * cos_alpha + sa * sin_alpha;
    let uu = t - cos_alpha;
    let vv = s + sin_alpha * dot(a, b);
    let q = clamp(((vv * t - uu * s) * cos_alpha - vv) / ((vv * s + uu * t) * sin_alpha), -1.0, 1.0);
    let c_hat = a * q + warp_safe_normalize(c - a * dot(c, a)) * sqrt(max(1.0 - q * q, 0.0));
    let z = 1.0 - u.y * (1.0 - dot(c_hat, b));
    let d = b * z + warp_safe_normalize(c_hat - b * dot(c_hat, b)) * sqrt(max(1.0 - z * z, 0.0));
    return vec4<f32>(d, area);
}
