//! Ray set-up, the robust slab test and the watertight ray–triangle test.
//!
//! Every function here has a line-for-line twin in `shaders/bvh/traverse.wgsl`, so the CPU
//! reference traversal, the brute-force reference and the GPU kernels all decide hits with the
//! same floating-point operations in the same order.

use crate::geometry::Ray;
use glam::Vec3;

// ---------------------------------------------------------------------------------------------
// Conservative box test constants
// ---------------------------------------------------------------------------------------------

/// The factor the far slab distance is scaled by, `1 + 2⁻¹⁹ ≈ 1 + 32ε` (`ε = 2⁻²⁴`).
///
/// Ize ("Robust BVH Ray Traversal", JCGT 2013) shows that `1 + 2γ(3) ≈ 1 + 6ε` makes the slab
/// test itself conservative: rounding in `(b − o) · (1/d)` can never make a box the ray touches
/// look missed. The watertight triangle test, though, sees each vertex through its rounded
/// sheared coordinates, i.e. moved by a few ε times its distance from the ray origin, and may
/// report a hit on a ray that misses the exact triangle by that much. The box test is widened
/// further, to `32ε` relative, so that it keeps every hit the triangle test can report and the
/// BVH agrees with brute force exactly.
pub(crate) const FAR_SCALE: f32 = 1.0 + 1.0 / 524_288.0;

/// On a zero direction axis the slab test becomes "is the origin within δ of the slab", with
/// `δ = ZERO_AXIS_MARGIN · (|oᵢ| + the scene's largest coordinate)`: a margin far above the
/// triangle test's rounding on that axis, whatever the sizes involved.
pub(crate) const ZERO_AXIS_MARGIN: f32 = 1.0 / 262_144.0;

/// The watertight test's conditioning guard: a candidate hit is refused when
/// `|det| ≤ DET_EPS · Σ|products|` over the six products of the edge functions, i.e. when the
/// projected triangle is smaller than the rounding of its own edge functions.
///
/// Woop, Benthin and Wald recompute the edge functions in double precision when one of them
/// is zero; WGSL has no portable f64. Without either, a triangle far smaller than its distance
/// from the ray can collapse, after shearing, onto a few neighbouring floats: its edge functions
/// become rounding noise (e.g. `U = −0.5, V = W = 0` from products of 4.7·10⁶, for a 3·10⁻⁴
/// triangle 3·10³ away from the ray in tests/bvh.rs), and the sign test reports a hit. A
/// genuine hit has the ray inside the projected triangle, so its products are bounded by the
/// triangle's size and the guard only refuses slivers thinner than about 10⁻⁶ of their length.
/// Shared edges keep exactly negated edge functions, so closed meshes stay watertight.
pub(crate) const DET_EPS: f32 = 1.0 / 4_194_304.0;

/// Direction components smaller than this are treated as zero by the slab test, so that `1/d`
/// stays finite and `(b − o) · (1/d)` can never be `0 · ∞ = NaN`.
pub(crate) const TINY_DIR: f32 = 1e-30;

/// The finite stand-in for `1/d` on a zero axis.
pub(crate) const BIG_INV: f32 = 1e38;

/// Largest finite f32: hits at `t = ∞` (a degenerate triangle's `T/det` overflowing) are refused.
pub(crate) const T_LIMIT: f32 = f32::MAX;

// ---------------------------------------------------------------------------------------------
// Per-ray constants
// ---------------------------------------------------------------------------------------------

/// A ray prepared for traversal: the shear of Woop, Benthin and Wald's watertight test and the
/// slab-test reciprocals.
#[derive(Clone, Copy, Debug)]
pub(crate) struct PreparedRay {
    pub org: Vec3,
    /// Axis permutation: `kz` is the dominant axis of the direction; `kx`, `ky` keep the winding.
    pub kx: usize,
    pub ky: usize,
    pub kz: usize,
    /// Shear `(d[kx]/d[kz], d[ky]/d[kz], 1/d[kz])`.
    pub shear: Vec3,
    /// Slab reciprocals: `1/d` on ordinary axes, [`BIG_INV`] on zero axes.
    pub inv: Vec3,
    /// Origins the lower and upper slab planes are measured from. They equal `org` on ordinary
    /// axes; on a zero axis they sit δ ([`ZERO_AXIS_MARGIN`]) beyond the ray's position on both
    /// sides, which turns the zero axis into the test `lo − δ < o < hi + δ` (a conservative "is
    /// the origin inside the slab") without any NaN, whatever the sign of the zero.
    pub org_lo: Vec3,
    pub org_hi: Vec3,
    pub t_min: f32,
    /// `min(t_max, f32::MAX)`.
    pub t_max: f32,
}

impl PreparedRay {
    /// Prepares `ray` for a scene whose coordinates are at most `scene_scale` in magnitude;
    /// `None` for a zero direction or an empty `[t_min, t_max]`, which hit nothing.
    pub fn new(ray: &Ray, scene_scale: f32) -> Option<PreparedRay> {
        let d = ray.dir;
        let a = d.abs();
        let kz = if a.x >= a.y && a.x >= a.z {
            0
        } else if a.y >= a.z {
            1
        } else {
            2
        };
        let t_max = ray.t_max.min(T_LIMIT);
        // Written so that NaN components or bounds also refuse the ray.
        let usable = a[kz] > 0.0 && ray.t_min <= t_max;
        if !usable {
            return None;
        }
        let mut kx = if kz == 2 { 0 } else { kz + 1 };
        let mut ky = if kx == 2 { 0 } else { kx + 1 };
        if d[kz] < 0.0 {
            std::mem::swap(&mut kx, &mut ky);
        }
        let shear = Vec3::new(d[kx] / d[kz], d[ky] / d[kz], 1.0 / d[kz]);

        let o = ray.origin;
        let mut inv = Vec3::ZERO;
        let mut org_lo = o;
        let mut org_hi = o;
        for i in 0..3 {
            if d[i].abs() < TINY_DIR {
                let delta = (o[i].abs() + scene_scale) * ZERO_AXIS_MARGIN;
                inv[i] = BIG_INV;
                org_lo[i] = o[i] + delta;
                org_hi[i] = o[i] - delta;
            } else {
                inv[i] = 1.0 / d[i];
            }
        }
        Some(PreparedRay {
            org: o,
            kx,
            ky,
            kz,
            shear,
            inv,
            org_lo,
            org_hi,
            t_min: ray.t_min,
            t_max,
        })
    }

    /// The robust slab test against `[lo, hi]` for `t` in `[t_min, t_far]`: the entry distance
    /// when the ray may touch the box, `None` when it certainly misses.
    #[inline(always)]
    pub fn slab(&self, lo: Vec3, hi: Vec3, t_far: f32) -> Option<f32> {
        let t0 = (lo - self.org_lo) * self.inv;
        let t1 = (hi - self.org_hi) * self.inv;
        let near = t0.min(t1).max_element().max(self.t_min);
        let far = t0.max(t1).min_element().min(t_far) * FAR_SCALE;
        if near <= far {
            Some(near)
        } else {
            None
        }
    }

    /// The watertight test (Woop, Benthin, Wald, JCGT 2013) without back-face culling: `(t, u, v)`
    /// with `u`, `v` the barycentric weights of `p1` and `p2`, for a hit with `t` in
    /// `[t_min, t_max]` (the ray's own `t_max` is not consulted: callers pass the current closest).
    ///
    /// The edge functions of a shared edge are computed from the same sheared vertex coordinates in
    /// both triangles and come out as exact negations of each other, so a ray through the edge
    /// is accepted by at least one of them: closed meshes have no cracks.
    #[inline(always)]
    pub fn triangle(&self, p0: Vec3, p1: Vec3, p2: Vec3, t_max: f32) -> Option<(f32, f32, f32)> {
        let (kx, ky, kz) = (self.kx, self.ky, self.kz);
        let a = p0 - self.org;
        let b = p1 - self.org;
        let c = p2 - self.org;
        let ax = a[kx] - self.shear.x * a[kz];
        let ay = a[ky] - self.shear.y * a[kz];
        let bx = b[kx] - self.shear.x * b[kz];
        let by = b[ky] - self.shear.y * b[kz];
        let cx = c[kx] - self.shear.x * c[kz];
        let cy = c[ky] - self.shear.y * c[kz];
        let (p0, p1) = (cx * by, cy * bx);
        let (p2, p3) = (ax * cy, ay * cx);
        let (p4, p5) = (bx * ay, by * ax);
        let u = p0 - p1;
        let v = p2 - p3;
        let w = p4 - p5;
        if (u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0) {
            return None;
        }
        // The conditioning guard (see [`DET_EPS`]); it also refuses `det == 0`.
        let det = u + v + w;
        let noise = DET_EPS * (p0.abs() + p1.abs() + p2.abs() + p3.abs() + p4.abs() + p5.abs());
        let reliable = det.abs() > noise;
        if !reliable {
            return None;
        }
        let az = self.shear.z * a[kz];
        let bz = self.shear.z * b[kz];
        let cz = self.shear.z * c[kz];
        let t = (u * az + v * bz + w * cz) / det;
        if t >= self.t_min && t <= t_max {
            Some((t, v / det, w / det))
        } else {
            None
        }
    }
}
