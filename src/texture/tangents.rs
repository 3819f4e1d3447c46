//! Tangents for normal-mapped primitives that have no TANGENT attribute, as glTF asks
//! (specification §3.7.2.1: "client implementations SHOULD calculate tangents using default
//! MikkTSpace algorithms"). The MikkTSpace algorithm itself is the `mikktspace` crate (a port of
//! Morten Mikkelsen's reference implementation); this file adapts a primitive's indexed triangle
//! list to it. Called by the glTF loader (`src/scene/gltf.rs`) in the primitive's local space,
//! before the world transform. No WGSL twin: the kernel reads the result per triangle corner
//! from the attribute buffer (`src/texture/attributes.rs`).

use glam::Vec3;

struct Primitive<'a> {
    positions: &'a [[f32; 3]],
    normals: &'a [[f32; 3]],
    uvs: &'a [[f32; 2]],
    triangles: &'a [[u32; 3]],
    out: Vec<[[f32; 4]; 3]>,
}

impl Primitive<'_> {
    fn vertex(&self, face: usize, vert: usize) -> usize {
        self.triangles[face][vert] as usize
    }

    fn flat_normal(&self, face: usize) -> [f32; 3] {
        let p = self.triangles[face].map(|i| Vec3::from_array(self.positions[i as usize]));
        (p[1] - p[0])
            .cross(p[2] - p[0])
            .normalize_or_zero()
            .to_array()
    }
}

impl mikktspace::Geometry for Primitive<'_> {
    fn num_faces(&self) -> usize {
        self.triangles.len()
    }

    fn num_vertices_of_face(&self, _face: usize) -> usize {
        3
    }

    fn position(&self, face: usize, vert: usize) -> [f32; 3] {
        self.positions[self.vertex(face, vert)]
    }

    fn normal(&self, face: usize, vert: usize) -> [f32; 3] {
        match self.normals.get(self.vertex(face, vert)) {
            Some(n) if Vec3::from_array(*n).length_squared() > 0.0 => *n,
            _ => self.flat_normal(face),
        }
    }

    fn tex_coord(&self, face: usize, vert: usize) -> [f32; 2] {
        self.uvs
            .get(self.vertex(face, vert))
            .copied()
            .unwrap_or([0.0; 2])
    }

    fn set_tangent_encoded(&mut self, tangent: [f32; 4], face: usize, vert: usize) {
        self.out[face][vert] = tangent;
    }
}

/// MikkTSpace tangents (xyz unit, w = ±1: bitangent = w · (n × t)) for each corner of each
/// triangle (`triangles` index `positions`, `normals` and `uvs`; empty `normals` or `uvs` mean
/// flat normals and zero UVs). Corners the algorithm leaves without a usable tangent
/// (degenerate triangles or UVs) get any unit vector orthogonal to their normal, w = 1.
pub fn generate(
    positions: &[[f32; 3]],
    normals: &[[f32; 3]],
    uvs: &[[f32; 2]],
    triangles: &[[u32; 3]],
) -> Vec<[[f32; 4]; 3]> {
    let mut prim = Primitive {
        positions,
        normals,
        uvs,
        triangles,
        out: vec![[[0.0; 4]; 3]; triangles.len()],
    };
    if !triangles.is_empty() {
        mikktspace::generate_tangents(&mut prim);
    }
    let mut out = std::mem::take(&mut prim.out);
    for (face, corners) in out.iter_mut().enumerate() {
        for (vert, t) in corners.iter_mut().enumerate() {
            let v = Vec3::new(t[0], t[1], t[2]);
            if v.is_finite() && v.length_squared() > 1e-12 && t[3].is_finite() {
                let w = if t[3] < 0.0 { -1.0 } else { 1.0 };
                *t = v.normalize().extend(w).to_array();
            } else {
                use mikktspace::Geometry;
                let n = Vec3::from_array(prim.normal(face, vert));
                let n = if n.length_squared() > 0.0 { n } else { Vec3::Z };
                *t = n.any_orthonormal_vector().extend(1.0).to_array();
            }
        }
    }
    out
}
