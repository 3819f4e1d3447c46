//! The scene's one rectangular light, for the estimators that sample a rectangle as a whole
//! (`light-rect`, `light-centre`): a parallelogram made of exactly two emissive triangles that
//! share a diagonal, of one radiance. Light-area sampling picks a triangle and then a point on
//! it, so a grid or strata of its samples are not a grid or strata of the rectangle; these
//! estimators map one 2D sample onto the parallelogram directly.

use super::Scene;
use crate::geometry::triangle_normal;
use glam::Vec3;

/// A parallelogram light: points `corner + u·edge_u + v·edge_v` for (u, v) in the unit square.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RectLight {
    pub corner: Vec3,
    pub edge_u: Vec3,
    pub edge_v: Vec3,
    /// Unit normal of the emitting (front) face.
    pub normal: Vec3,
    pub area: f32,
    pub emission: Vec3,
    pub two_sided: bool,
}

impl RectLight {
    /// The centre of the parallelogram.
    pub fn centre(&self) -> Vec3 {
        self.corner + 0.5 * (self.edge_u + self.edge_v)
    }
}

impl Scene {
    /// The scene's emitters as one parallelogram light, or why they are not one.
    pub fn rect_light(&self) -> Result<RectLight, String> {
        let lights = &self.area_lights;
        if lights.len() != 2 {
            return Err(format!(
                "{} has {} emissive triangles; the rectangle-light strategies need exactly two \
                 forming one parallelogram (use light-area)",
                self.name,
                lights.len()
            ));
        }
        let (a, b) = (lights[0], lights[1]);
        if a.emission != b.emission || a.two_sided != b.two_sided {
            return Err(format!(
                "{}: its two emissive triangles differ in radiance or sidedness, so they are not \
                 one rectangular light (use light-area)",
                self.name
            ));
        }
        let pa = self.positions[a.triangle as usize];
        let pb = self.positions[b.triangle as usize];
        let scale = pa
            .iter()
            .chain(&pb)
            .map(|p| (*p - pa[0]).length())
            .fold(0.0f32, f32::max);
        let tol = 1e-4 * scale.max(f32::MIN_POSITIVE);
        let near = |p: Vec3, q: Vec3| (p - q).length() <= tol;
        // The shared diagonal: two vertices of a that are also vertices of b.
        let shared: Vec<usize> = (0..3)
            .filter(|&i| pb.iter().any(|&q| near(pa[i], q)))
            .collect();
        let not_rect = || {
            format!(
                "{}: its two emissive triangles do not form a parallelogram, so they are not one \
                 rectangular light (use light-area)",
                self.name
            )
        };
        if shared.len() != 2 {
            return Err(not_rect());
        }
        let apex_a = pa[3 - shared[0] - shared[1]];
        let apex_b = match pb
            .iter()
            .find(|&&q| !near(q, pa[shared[0]]) && !near(q, pa[shared[1]]))
        {
            Some(&q) => q,
            None => return Err(not_rect()),
        };
        let (s0, s1) = (pa[shared[0]], pa[shared[1]]);
        // A parallelogram: the two apexes are point-symmetric about the diagonal's midpoint.
        if !near(apex_a + apex_b, s0 + s1) {
            return Err(not_rect());
        }
        let (edge_u, edge_v) = (s0 - apex_a, s1 - apex_a);
        let cross = edge_u.cross(edge_v);
        let front_a = triangle_normal(&pa);
        let front_b = triangle_normal(&pb);
        if front_a.dot(front_b) <= 0.0 {
            return Err(format!(
                "{}: its two emissive triangles face opposite ways, so they are not one \
                 rectangular light (use light-area)",
                self.name
            ));
        }
        Ok(RectLight {
            corner: apex_a,
            edge_u,
            edge_v,
            normal: front_a.normalize(),
            area: cross.length(),
            emission: a.emission,
            two_sided: a.two_sided,
        })
    }
}
