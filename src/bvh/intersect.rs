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

/// `1 + 2γ(3)` with `γ(n) = nε / (1 − nε)`, `ε = 2⁻²⁴`, rounded up to the next f32: the factor
/// Ize ("Robust BVH Ray Traversal", JCGT 2013) scales the far slab distance by so that rounding in
/// `(b − o) · (1/d)` can never make a box that the ray touches look missed.
pub(crate) const FAR_SCALE: f32 = 1.000_000_4;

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
    /// axes; on a zero axis they sit a small δ inside the ray's position from both sides, which
    /// turns the zero axis into the test `lo − δ < o < hi + δ` (a conservative "is the origin
    /// inside the slab") without any NaN, whatever the sign of the zero.
    pub org_lo: Vec3,
    pub org_hi: Vec3,
    pub t_min: f32,
    /// `min(t_max, f32::MAX)`.
    pub t_max: f32,
}

impl PreparedRay {
    /// Prepares `ray`; `None` for a zero direction or an empty `[t_min, t_max]`, which hit nothing.
    pub fn new(ray: &Ray) -> Option<PreparedRay> {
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
        if !(a[kz] > 0.0) || !(ray.t_min <= t_max) {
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
                let delta = (o[i].abs() + 1.0) * (1.0 / 1_048_576.0);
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
        let u = cx * by - cy * bx;
        let v = ax * cy - ay * cx;
        let w = bx * ay - by * ax;
        if (u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0) {
            return None;
        }
        let det = u + v + w;
        if det == 0.0 {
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
