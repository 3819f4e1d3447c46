//! Warps: maps from the unit square onto hemispheres, triangles and spherical triangles, each
//! with its density. The WGSL twin `shaders/warp.wgsl` (import path `pathlab::warp`) computes the same formulas in
//! the same order in f32 (tests/warps.rs checks both sides agree and that every warp draws from
//! the density it claims).
//!
//! Directions on the hemisphere are in a local frame with the normal along +Z; the render
//! kernels rotate them with `onb`.

use glam::Vec3;
use std::f32::consts::PI;

// ---------------------------------------------------------------------------------------------
// Hemispheres
// ---------------------------------------------------------------------------------------------

/// Uniform direction on the hemisphere z ≥ 0: z = u₀ is uniform because the area of a zone of
/// the sphere is proportional to its height (Archimedes). Density 1 / 2π.
pub fn uniform_hemisphere(u: [f32; 2]) -> Vec3 {
    let z = u[0];
    let r = (1.0 - z * z).max(0.0).sqrt();
    let phi = 2.0 * PI * u[1];
    Vec3::new(r * phi.cos(), r * phi.sin(), z)
}

/// Solid-angle density of [`uniform_hemisphere`] at unit direction `d`.
pub fn uniform_hemisphere_pdf(d: Vec3) -> f32 {
    if d.z >= 0.0 {
        0.5 / PI
    } else {
        0.0
    }
}

/// Cosine-weighted direction on the hemisphere z ≥ 0 (Malley's method: a uniform point of the
/// unit disk lifted onto the hemisphere). Density cos θ / π.
pub fn cosine_hemisphere(u: [f32; 2]) -> Vec3 {
    let r = u[0].sqrt();
    let phi = 2.0 * PI * u[1];
    let z = (1.0 - u[0]).max(0.0).sqrt();
    Vec3::new(r * phi.cos(), r * phi.sin(), z)
}

/// Solid-angle density of [`cosine_hemisphere`] at unit direction `d`.
pub fn cosine_hemisphere_pdf(d: Vec3) -> f32 {
    d.z.max(0.0) / PI
}

// ---------------------------------------------------------------------------------------------
// Triangles by area
// ---------------------------------------------------------------------------------------------

/// Barycentric coordinates (b₁, b₂) of a uniform point of a triangle by area: the square-root
/// warp folds the unit square onto the triangle without the rejection of a fold-over.
pub fn uniform_triangle_barycentric(u: [f32; 2]) -> [f32; 2] {
    let su = u[0].sqrt();
    [su * (1.0 - u[1]), su * u[1]]
}

/// A uniform point of triangle `p` by area. Density 1 / A.
pub fn uniform_triangle(u: [f32; 2], p: &[Vec3; 3]) -> Vec3 {
    let [b1, b2] = uniform_triangle_barycentric(u);
    p[0] + (p[1] - p[0]) * b1 + (p[2] - p[0]) * b2
}

/// Barycentric coordinates (b₁, b₂) of point `x` in the plane of triangle `p`.
pub fn triangle_barycentric(x: Vec3, p: &[Vec3; 3]) -> [f32; 2] {
    let (e1, e2, d) = (p[1] - p[0], p[2] - p[0], x - p[0]);
    let (d11, d12, d22) = (e1.dot(e1), e1.dot(e2), e2.dot(e2));
    let (d1, d2) = (d.dot(e1), d.dot(e2));
    let det = d11 * d22 - d12 * d12;
    [(d22 * d1 - d12 * d2) / det, (d11 * d2 - d12 * d1) / det]
}

/// Area density of [`uniform_triangle`] at `x`: 1 / A inside the triangle (to a relative margin
/// of 1e-5 in barycentric coordinates), 0 outside.
pub fn uniform_triangle_pdf(x: Vec3, p: &[Vec3; 3]) -> f32 {
    let area = 0.5 * (p[1] - p[0]).cross(p[2] - p[0]).length();
    let [b1, b2] = triangle_barycentric(x, p);
    let eps = 1e-5;
    if area > 0.0 && b1 >= -eps && b2 >= -eps && b1 + b2 <= 1.0 + eps {
        1.0 / area
    } else {
        0.0
    }
}

// ---------------------------------------------------------------------------------------------
// Spherical triangles by solid angle (Arvo 1995)
// ---------------------------------------------------------------------------------------------

/// The normalised vector, or zero for a zero vector (the twin of `warp_safe_normalize`).
fn safe_normalize(v: Vec3) -> Vec3 {
    let l = v.length();
    if l > 0.0 {
        v / l
    } else {
        Vec3::ZERO
    }
}

/// Solid angle of the spherical triangle of unit vectors `a`, `b`, `c` (Van Oosterom &
/// Strackee 1983: tan(Ω/2) = |a · (b × c)| / (1 + a·b + b·c + c·a)). One atan2 instead of
/// Girard's excess α + β + γ − π, which cancels catastrophically for small triangles.
pub fn spherical_triangle_solid_angle(a: Vec3, b: Vec3, c: Vec3) -> f32 {
    let num = a.dot(b.cross(c)).abs();
    let den = 1.0 + a.dot(b) + b.dot(c) + c.dot(a);
    2.0 * num.atan2(den)
}

/// A direction uniform by solid angle in the spherical triangle of unit vectors `a`, `b`, `c`
/// (Arvo 1995, "Stratified Sampling of Spherical Triangles"): u₀ picks the sub-triangle A B Ĉ
/// of area u₀ Ω, whose vertex Ĉ on the arc A C follows in closed form; u₁ then picks a point of
/// the arc B Ĉ by the cosine to B. Returns the direction and the solid angle Ω (the density is
/// 1 / Ω); `None` for a degenerate triangle.
///
/// The angle α at A enters only through its cosine and sine, taken from the great circles'
/// normals without an inverse trigonometric function, and sin(Â − α), cos(Â − α) are expanded:
/// f32 inverse trigonometry on GPUs is far less accurate than sin and cos.
pub fn spherical_triangle(u: [f32; 2], a: Vec3, b: Vec3, c: Vec3) -> Option<(Vec3, f32)> {
    let area = spherical_triangle_solid_angle(a, b, c);
    let n_ab = safe_normalize(a.cross(b));
    let n_ac = safe_normalize(a.cross(c));
    let cos_alpha = n_ab.dot(n_ac).clamp(-1.0, 1.0);
    let sin_alpha = n_ab.cross(n_ac).length();
    // Degenerate (or NaN) triangles give no sample.
    if area.is_nan() || area <= 0.0 || sin_alpha.is_nan() || sin_alpha <= 0.0 {
        return None;
    }
    let area_hat = u[0] * area;
    let (sa, ca) = (area_hat.sin(), area_hat.cos());
    let s = sa * cos_alpha - ca * sin_alpha;
    let t = ca * cos_alpha + sa * sin_alpha;
    let uu = t - cos_alpha;
    let vv = s + sin_alpha * a.dot(b);
    let q =
        (((vv * t - uu * s) * cos_alpha - vv) / ((vv * s + uu * t) * sin_alpha)).clamp(-1.0, 1.0);
    let c_hat = a * q + safe_normalize(c - a * c.dot(a)) * (1.0 - q * q).max(0.0).sqrt();
    let z = 1.0 - u[1] * (1.0 - c_hat.dot(b));
    let d = b * z + safe_normalize(c_hat - b * c_hat.dot(b)) * (1.0 - z * z).max(0.0).sqrt();
    Some((d, area))
}

/// Whether unit direction `d` lies in the spherical triangle `a`, `b`, `c` (either winding):
/// on the inner side of all three great circles.
pub fn in_spherical_triangle(d: Vec3, a: Vec3, b: Vec3, c: Vec3) -> bool {
    let s = a.dot(b.cross(c)).signum();
    let eps = -1e-6;
    s * d.dot(a.cross(b)) >= eps && s * d.dot(b.cross(c)) >= eps && s * d.dot(c.cross(a)) >= eps
}

/// Solid-angle density of [`spherical_triangle`] at unit direction `d`: 1 / Ω inside, else 0.
pub fn spherical_triangle_pdf(d: Vec3, a: Vec3, b: Vec3, c: Vec3) -> f32 {
    let omega = spherical_triangle_solid_angle(a, b, c);
    if omega > 0.0 && in_spherical_triangle(d, a, b, c) {
        1.0 / omega
    } else {
        0.0
    }
}
