//! Deterministic synthetic geometry and rays for testing and benchmarking the BVH: random and
//! adversarial triangle soups, closed meshes with exactly shared vertices, and a 1M-triangle
//! displaced sphere.

use crate::geometry::{Aabb, Ray};
use glam::{Mat3, Vec3};

// ---------------------------------------------------------------------------------------------
// Random numbers
// ---------------------------------------------------------------------------------------------

/// PCG32 (O'Neill 2014): small, fast and reproducible from its seed.
#[derive(Clone, Debug)]
pub struct Rng {
    state: u64,
    inc: u64,
}

impl Rng {
    pub fn new(seed: u64) -> Rng {
        let mut r = Rng {
            state: 0,
            inc: (seed << 1) | 1,
        };
        r.next_u32();
        r.state = r.state.wrapping_add(0x853c_49e6_748f_ea9b ^ seed);
        r.next_u32();
        r
    }

    pub fn next_u32(&mut self) -> u32 {
        let old = self.state;
        self.state = old
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(self.inc);
        let xorshifted = (((old >> 18) ^ old) >> 27) as u32;
        let rot = (old >> 59) as u32;
        xorshifted.rotate_right(rot)
    }

    /// Uniform in `[0, 1)`.
    pub fn f32(&mut self) -> f32 {
        (self.next_u32() >> 8) as f32 * (1.0 / 16_777_216.0)
    }

    /// Uniform in `[lo, hi)`.
    pub fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.f32()
    }

    /// Uniform in `0..n`.
    pub fn below(&mut self, n: usize) -> usize {
        ((self.next_u32() as u64 * n as u64) >> 32) as usize
    }

    pub fn vec3(&mut self, lo: Vec3, hi: Vec3) -> Vec3 {
        Vec3::new(
            self.range(lo.x, hi.x),
            self.range(lo.y, hi.y),
            self.range(lo.z, hi.z),
        )
    }

    /// Uniform on the unit sphere.
    pub fn unit_vector(&mut self) -> Vec3 {
        let z = self.range(-1.0, 1.0);
        let phi = self.range(0.0, std::f32::consts::TAU);
        let s = (1.0 - z * z).max(0.0).sqrt();
        Vec3::new(s * phi.cos(), s * phi.sin(), z)
    }

    /// A uniform point of triangle `p`.
    pub fn point_on(&mut self, p: &[Vec3; 3]) -> Vec3 {
        let (mut a, mut b) = (self.f32(), self.f32());
        if a + b > 1.0 {
            a = 1.0 - a;
            b = 1.0 - b;
        }
        p[0] + a * (p[1] - p[0]) + b * (p[2] - p[0])
    }
}

// ---------------------------------------------------------------------------------------------
// Triangle soups
// ---------------------------------------------------------------------------------------------

/// `n` triangles with corners within `size` of uniform centres in the unit cube.
pub fn random_soup(n: usize, size: f32, rng: &mut Rng) -> Vec<[Vec3; 3]> {
    (0..n)
        .map(|_| {
            let c = rng.vec3(Vec3::ZERO, Vec3::ONE);
            let s = Vec3::splat(size);
            [
                c + rng.vec3(-s, s),
                c + rng.vec3(-s, s),
                c + rng.vec3(-s, s),
            ]
        })
        .collect()
}

/// A soup meant to break things: zero-area triangles (points, collinear corners, repeated
/// corners), exact duplicates and coincident copies, triangles spanning eight orders of
/// magnitude in size, axis-aligned quads on shared planes, all offset by `offset` from the
/// origin.
pub fn adversarial_soup(offset: Vec3, rng: &mut Rng) -> Vec<[Vec3; 3]> {
    let mut tris = random_soup(600, 0.05, rng);
    // Zero-area triangles: single points, collinear corners, a repeated corner.
    for _ in 0..100 {
        let p = rng.vec3(Vec3::ZERO, Vec3::ONE);
        tris.push([p, p, p]);
        let d = rng.vec3(Vec3::splat(-0.1), Vec3::splat(0.1));
        tris.push([p, p + d, p + 2.0 * d]);
        let q = rng.vec3(Vec3::ZERO, Vec3::ONE);
        tris.push([p, q, p]);
    }
    // Duplicates of existing triangles, and one triangle repeated many times.
    for _ in 0..200 {
        let t = tris[rng.below(600)];
        tris.push(t);
    }
    let stack = tris[0];
    tris.extend(std::iter::repeat_n(stack, 64));
    // Sizes from 1e-4 to 1e4.
    for k in 0..200 {
        let size = 10f32.powf(-4.0 + 8.0 * (k as f32 / 199.0));
        let c = rng.vec3(Vec3::ZERO, Vec3::ONE);
        tris.push([
            c,
            c + size * rng.unit_vector(),
            c + size * rng.unit_vector(),
        ]);
    }
    // Axis-aligned quads on the planes x, y, z ∈ {0, 0.5, 1}, sharing edges on a grid.
    for axis in 0..3 {
        for &level in &[0.0f32, 0.5, 1.0] {
            for i in 0..4 {
                for j in 0..4 {
                    let corner = |a: usize, b: usize| {
                        let mut p = Vec3::ZERO;
                        p[axis] = level;
                        p[(axis + 1) % 3] = a as f32 * 0.25;
                        p[(axis + 2) % 3] = b as f32 * 0.25;
                        p
                    };
                    let (p00, p10, p11, p01) = (
                        corner(i, j),
                        corner(i + 1, j),
                        corner(i + 1, j + 1),
                        corner(i, j + 1),
                    );
                    tris.push([p00, p10, p11]);
                    tris.push([p00, p11, p01]);
                }
            }
        }
    }
    for t in &mut tris {
        for p in t.iter_mut() {
            *p += offset;
        }
    }
    tris
}

// ---------------------------------------------------------------------------------------------
// Closed meshes
// ---------------------------------------------------------------------------------------------

/// A closed mesh as a vertex array and index triples, so that neighbouring triangles share
/// bit-identical corners.
#[derive(Clone, Debug)]
pub struct IndexedMesh {
    pub vertices: Vec<Vec3>,
    pub faces: Vec<[u32; 3]>,
}

impl IndexedMesh {
    pub fn triangles(&self) -> Vec<[Vec3; 3]> {
        self.faces
            .iter()
            .map(|f| f.map(|i| self.vertices[i as usize]))
            .collect()
    }

    /// Every edge once, as a pair of vertex indices.
    pub fn edges(&self) -> Vec<(u32, u32)> {
        let mut e: Vec<(u32, u32)> = self
            .faces
            .iter()
            .flat_map(|f| [(f[0], f[1]), (f[1], f[2]), (f[2], f[0])])
            .map(|(a, b)| (a.min(b), a.max(b)))
            .collect();
        e.sort_unstable();
        e.dedup();
        e
    }

    /// Applies `p ↦ m p + offset` to every vertex.
    pub fn transform(&mut self, m: Mat3, offset: Vec3) {
        for v in &mut self.vertices {
            *v = m * *v + offset;
        }
    }
}

/// The cube `[-1, 1]³` with each face cut into `n × n` quads (two triangles each), vertices
/// shared between faces along the cube's edges.
pub fn tessellated_cube(n: u32) -> IndexedMesh {
    let mut vertices = Vec::new();
    let mut lookup = std::collections::HashMap::new();
    let mut vertex = |l: [u32; 3], vertices: &mut Vec<Vec3>| -> u32 {
        *lookup.entry(l).or_insert_with(|| {
            vertices
                .push(Vec3::new(l[0] as f32, l[1] as f32, l[2] as f32) * (2.0 / n as f32) - 1.0);
            vertices.len() as u32 - 1
        })
    };
    let mut faces = Vec::new();
    for axis in 0..3 {
        for side in [0, n] {
            for i in 0..n {
                for j in 0..n {
                    let lattice = |a: u32, b: u32| {
                        let mut l = [0u32; 3];
                        l[axis] = side;
                        l[(axis + 1) % 3] = a;
                        l[(axis + 2) % 3] = b;
                        l
                    };
                    let q = [
                        vertex(lattice(i, j), &mut vertices),
                        vertex(lattice(i + 1, j), &mut vertices),
                        vertex(lattice(i + 1, j + 1), &mut vertices),
                        vertex(lattice(i, j + 1), &mut vertices),
                    ];
                    faces.push([q[0], q[1], q[2]]);
                    faces.push([q[0], q[2], q[3]]);
                }
            }
        }
    }
    IndexedMesh { vertices, faces }
}

/// A latitude–longitude sphere of `rings × segments` quads, radius displaced by `radius(dir)`;
/// its poles are single vertices, so the quads there degenerate to triangles plus zero-area
/// slivers.
pub fn uv_sphere(rings: u32, segments: u32, radius: impl Fn(Vec3) -> f32) -> IndexedMesh {
    let mut vertices = Vec::with_capacity(((rings - 1) * segments + 2) as usize);
    vertices.push(Vec3::Z * radius(Vec3::Z));
    for i in 1..rings {
        let theta = std::f32::consts::PI * i as f32 / rings as f32;
        for j in 0..segments {
            let phi = std::f32::consts::TAU * j as f32 / segments as f32;
            let d = Vec3::new(
                theta.sin() * phi.cos(),
                theta.sin() * phi.sin(),
                theta.cos(),
            );
            vertices.push(d * radius(d));
        }
    }
    vertices.push(-Vec3::Z * radius(-Vec3::Z));
    let south = vertices.len() as u32 - 1;
    let at = |i: u32, j: u32| -> u32 {
        if i == 0 {
            0
        } else if i == rings {
            south
        } else {
            1 + (i - 1) * segments + (j % segments)
        }
    };
    let mut faces = Vec::with_capacity((2 * rings * segments) as usize);
    for i in 0..rings {
        for j in 0..segments {
            let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
            faces.push([a, b, c]);
            faces.push([a, c, d]);
        }
    }
    IndexedMesh { vertices, faces }
}

/// The benchmark's synthetic mesh: a bumpy sphere of `2 · 500 · 1000 = 1,000,000` triangles
/// (the rings next to the poles include zero-area slivers).
pub fn displaced_sphere_1m() -> Vec<[Vec3; 3]> {
    uv_sphere(500, 1000, |d| {
        1.0 + 0.05 * (13.0 * d.x).sin() * (11.0 * d.y).cos() + 0.02 * (37.0 * d.z).sin()
    })
    .triangles()
}

// ---------------------------------------------------------------------------------------------
// Rays
// ---------------------------------------------------------------------------------------------

/// Rays from uniform points of `bounds` grown by half its size, in uniform directions, with
/// `t` in `[0, ∞]`.
pub fn random_rays(bounds: &Aabb, n: usize, rng: &mut Rng) -> Vec<Ray> {
    let e = bounds.extent();
    let (lo, hi) = (bounds.min - 0.5 * e, bounds.max + 0.5 * e);
    (0..n)
        .map(|_| Ray::new(rng.vec3(lo, hi), rng.unit_vector()))
        .collect()
}

/// Rays from uniform points of `bounds` towards random corners of random triangles of
/// `positions` (so most of them hit), with unnormalised directions.
pub fn aimed_rays(positions: &[[Vec3; 3]], bounds: &Aabb, n: usize, rng: &mut Rng) -> Vec<Ray> {
    (0..n)
        .map(|_| {
            let o = rng.vec3(bounds.min, bounds.max);
            let tri = &positions[rng.below(positions.len())];
            let target = rng.point_on(tri);
            Ray::new(o, target - o)
        })
        .collect()
}

/// Bounds of a triangle list.
pub fn bounds(positions: &[[Vec3; 3]]) -> Aabb {
    let mut b = Aabb::EMPTY;
    for t in positions {
        for &p in t {
            b.grow(p);
        }
    }
    b
}
