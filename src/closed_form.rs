//! Closed forms the tests, the stress suite and the figures compare renders with: the
//! furnace's expected value and Lambert's formula for the irradiance from a polygon. In f64, so
//! that they stay exact where the renders are stressed (tiny lights, extreme scales).

use glam::DVec3;

/// The expected pixel value of a closed furnace (every surface albedo `albedo`, emission
/// `emission`; `scene::builtin::furnace_sphere`) at maximum path depth `max_depth`:
/// `L_e (1 − ρ^d) / (1 − ρ)`, or `L_e · d` for ρ = 1.
pub fn furnace(albedo: f64, emission: f64, max_depth: u32) -> f64 {
    if (1.0 - albedo).abs() < 1e-12 {
        emission * max_depth as f64
    } else {
        emission * (1.0 - albedo.powi(max_depth as i32)) / (1.0 - albedo)
    }
}

/// Irradiance at `x` (surface normal `n`) from a planar polygon of uniform radiance `radiance`,
/// by Lambert's formula for polygons:
///
/// ```text
///     E = (L / 2) Σ_i Θ_i (n · γ̂_i)
/// ```
///
/// over the polygon's edges, where Θ_i is the angle edge i subtends at x and γ̂_i the unit normal
/// of the plane through x and edge i. The edges are taken in the order that makes every term
/// positive for a polygon seen from its front: with `a = v_i − x`, `b = v_{i+1} − x`,
/// γ̂_i = (b × a)/|b × a| and Θ_i = atan2(|a × b|, a · b).
///
/// `verts` is a simple planar polygon (convex or not) wound counter-clockwise around its front
/// (emitting) face, per the scene's emission convention; the polygon emits from that face only,
/// so the result is 0 when x is behind it. The part of the polygon below the horizon of (x, n)
/// is clipped away first, so the formula holds for any placement.
pub fn polygon_irradiance(x: DVec3, n: DVec3, verts: &[DVec3], radiance: f64) -> f64 {
    if verts.len() < 3 {
        return 0.0;
    }
    let n = n.normalize();
    let rel: Vec<DVec3> = verts.iter().map(|v| *v - x).collect();
    // Newell's method: the polygon's front normal, robust to a concave first corner.
    let mut front = DVec3::ZERO;
    for i in 0..rel.len() {
        let (p, q) = (rel[i], rel[(i + 1) % rel.len()]);
        front += DVec3::new(
            (p.y - q.y) * (p.z + q.z),
            (p.z - q.z) * (p.x + q.x),
            (p.x - q.x) * (p.y + q.y),
        );
    }
    // x sees the front face when it lies on the side the front normal points to.
    if rel[0].dot(front) >= 0.0 {
        return 0.0;
    }
    let clipped = clip_to_hemisphere(&rel, n);
    let mut sum = 0.0;
    for i in 0..clipped.len() {
        let (a, b) = (clipped[i], clipped[(i + 1) % clipped.len()]);
        let g = b.cross(a);
        let len = g.length();
        if len < 1e-300 {
            continue;
        }
        let theta = len.atan2(a.dot(b));
        sum += theta * n.dot(g / len);
    }
    (0.5 * radiance * sum).max(0.0)
}

/// Sutherland–Hodgman clip of a polygon (relative to x) to the half-space n · p ≥ 0.
fn clip_to_hemisphere(poly: &[DVec3], n: DVec3) -> Vec<DVec3> {
    let mut out = Vec::with_capacity(poly.len() + 2);
    for i in 0..poly.len() {
        let (p, q) = (poly[i], poly[(i + 1) % poly.len()]);
        let (dp, dq) = (n.dot(p), n.dot(q));
        if dp >= 0.0 {
            out.push(p);
        }
        if (dp >= 0.0) != (dq >= 0.0) {
            let t = dp / (dp - dq);
            out.push(p + (q - p) * t);
        }
    }
    out
}
