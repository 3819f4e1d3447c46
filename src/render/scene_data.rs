//! The scene as the render kernels read it: per-triangle shading data, materials and the light
//! table. Twins of the structs in `shaders/render/scene.wgsl` and `shaders/render/lights.wgsl`;
//! tests/layout.rs checks that both sides agree on every offset.

use crate::scene::Scene;
use bytemuck::{Pod, Zeroable};
use glam::Vec3;

/// Shading data of one triangle, indexed by the triangle's index in the scene.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct ShadeTri {
    /// Shading normals at the three corners.
    pub normal_a: [f32; 3],
    pub material: u32,
    pub normal_b: [f32; 3],
    /// Probability that light sampling picks this triangle; 0 for non-emitters.
    pub light_pmf: f32,
    pub normal_c: [f32; 3],
    pub area: f32,
    /// Unit geometric normal, pointing to the front face.
    pub ng: [f32; 3],
    pub _pad: u32,
}

/// No texture in a material's texture slot.
pub const NO_TEXTURE: u32 = u32::MAX;

/// A material as the kernels read it (64 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct GpuMaterial {
    /// rgb: linear base colour; a: alpha.
    pub base_color: [f32; 4],
    /// rgb: emitted radiance; w: 1 for two-sided emitters.
    pub emission: [f32; 4],
    /// glTF metalness and perceptual roughness (read by the metal_rough BSDF only).
    pub metallic: f32,
    pub roughness: f32,
    /// normalTexture.scale.
    pub normal_scale: f32,
    /// 0 for OPAQUE, the cutoff for MASK, −1 for BLEND.
    pub alpha_cutoff: f32,
    /// Texture slots: base colour, metallic-roughness, normal, emissive ([`NO_TEXTURE`]: none).
    pub textures: [u32; 4],
}

/// One emissive triangle with its alias-table entry.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct GpuLight {
    /// The triangle's first corner and its two edges from it.
    pub corner: [f32; 3],
    pub tri: u32,
    pub edge_a: [f32; 3],
    pub threshold: f32,
    pub edge_b: [f32; 3],
    pub alias_index: u32,
}

/// Triangles for the straight-line brute force on constants, as the linear map of each
/// triangle's coordinate system (Baldwin & Weber 2016) about its first corner: rows (b_i, p0_i),
/// i = 0, 1, 2, with (u, v, w) = (b_0·(p − p0), b_1·(p − p0), b_2·(p − p0)) for a point p, where
/// u and v are its barycentric weights of p1 and p2 and w = 0 on the triangle's plane. The map is
/// the inverse of [p1 − p0, p2 − p0, a] (computed in f64), with a the coordinate axis of the
/// normal's largest component, so that rows 0 and 1 have a zero and row 2 a one in that axis.
/// Mapping p − p0 rather than p keeps the rounding relative to the ray's distance from the
/// triangle, as Möller–Trumbore's is, not to its distance from the origin. A degenerate triangle
/// (no plane) gets rows that no ray hits: b_2 = 0, so w is never 0 at a finite t.
pub fn brute_force_transforms(positions: &[[Vec3; 3]]) -> Vec<[f32; 4]> {
    let mut out = Vec::with_capacity(3 * positions.len());
    for p in positions {
        let [p0, p1, p2] = p.map(|v| v.as_dvec3());
        let (e1, e2) = (p1 - p0, p2 - p0);
        let n = e1.cross(e2);
        let k = if n.x.abs() >= n.y.abs() && n.x.abs() >= n.z.abs() {
            0
        } else if n.y.abs() >= n.z.abs() {
            1
        } else {
            2
        };
        let mut axis = glam::DVec3::ZERO;
        axis[k] = 1.0;
        let m = glam::DMat3::from_cols(e1, e2, axis);
        let det = m.determinant();
        let mut rows = [[0.0f32; 4]; 3];
        if det.is_finite() && det != 0.0 && n[k] != 0.0 {
            // The columns of the transpose are the rows of the inverse.
            let inv = m.inverse().transpose();
            for (i, row) in rows.iter_mut().enumerate() {
                // Exactly what the inverse has there, without its rounding.
                let mut b = inv.col(i);
                b[k] = if i < 2 { 0.0 } else { 1.0 };
                *row = [b.x as f32, b.y as f32, b.z as f32, 0.0];
            }
        }
        for (i, row) in rows.iter_mut().enumerate() {
            row[3] = p[0][i];
        }
        out.extend(rows);
    }
    out
}

/// Import path of the brute-force kernel's triangles as constants ([`brute_force_wgsl`]).
pub const BRUTE_DATA: &str = "pathlab::trace::brute_data";

/// Scenes of at most this many triangles are tested in straight-line code, reading the
/// triangles as constants (`brute_const`; shaders/bvh/brute_force.wgsl is written out for
/// this many); larger ones are traced through the BVH.
pub const BRUTE_STRAIGHT_LINE_MAX: usize = 64;

/// The module [`BRUTE_DATA`] for scenes of at most [`BRUTE_STRAIGHT_LINE_MAX`] triangles (empty
/// ones get a single zero entry in each array):
/// - `brute_const`: the [`brute_force_transforms`] of `positions` as a WGSL constant array;
/// - `brute_shade`: each triangle's [`ShadeTri`] as four vec4 (the material index as an f32
///   value, exact below 2^24), which a hit carries out of the test that takes it
///   (`hit_shade` in shaders/bvh/brute_force.wgsl); zeros where `shade` is empty (a kernel that
///   only casts rays, or is composed for validation);
/// - `brute_flat`: whether every triangle's three corner normals are equal, so that the hit
///   carries one of them;
/// - `brute_light(i)`: light i's [`GpuLight`] and its triangle's [`ShadeTri`] as seven vec4
///   (indices as f32 values), a chain of selects over `lights` (zeros without lights), which
///   render::lights reads under the shader def CONST_LIGHTS, with either ray caster (a scene
///   the BVH traces gets this module with no triangles: `positions` empty).
///
/// The straight-line tests index the arrays at constant offsets, so the driver compiles the
/// scene into the code as immediates instead of loading it: on llvmpipe a load inside the
/// kernel's loops is an emulated per-lane gather even from a uniform buffer at a constant offset
/// (README "Where the time goes"). The literals are f32 (suffix `f`, Rust's shortest round-trip
/// form), so they parse to the same bits; a non-finite value (an edge of a triangle spanning
/// more than f32's range) makes the whole triangle zeros, which is never hit.
pub fn brute_force_wgsl(
    positions: &[[Vec3; 3]],
    shade: &[ShadeTri],
    lights: &[GpuLight],
) -> String {
    use std::fmt::Write as _;
    debug_assert!(positions.len() <= BRUTE_STRAIGHT_LINE_MAX);
    let mut rows = brute_force_transforms(positions);
    let mut shade_rows: Vec<[f32; 4]> = Vec::new();
    let mut flat = true;
    for i in 0..positions.len() {
        let st = shade.get(i).copied().unwrap_or_else(ShadeTri::zeroed);
        flat &= st.normal_a == st.normal_b && st.normal_a == st.normal_c;
        shade_rows.extend(shade_vec4s(&st));
    }
    if rows.is_empty() {
        rows.push([0.0; 4]);
    }
    if shade_rows.is_empty() {
        shade_rows.push([0.0; 4]);
    }
    let row = |s: &mut String, r: &[f32; 4]| vec4_line(s, "", r);
    let mut s = format!(
        "#define_import_path {BRUTE_DATA}\n\nconst brute_const = array<vec4<f32>, {}>(\n",
        rows.len()
    );
    for tri in rows.chunks(3) {
        let finite = tri.iter().flatten().all(|c| c.is_finite());
        for r in tri {
            row(&mut s, if finite { r } else { &[0.0; 4] });
        }
    }
    let _ = write!(
        s,
        ");\n\nconst brute_shade = array<vec4<f32>, {}>(\n",
        shade_rows.len()
    );
    for r in &shade_rows {
        row(&mut s, &r.map(|c| if c.is_finite() { c } else { 0.0 }));
    }
    let _ = writeln!(s, ");\n\nconst brute_flat = {flat};\n");
    // Light i's record and its triangle's shading record, seven vec4: a chain of selects over
    // the lights (no load, no indexed constant array, which naga would copy into a variable).
    let light_rows = |l: Option<&GpuLight>| -> Vec<[f32; 4]> {
        let Some(l) = l else {
            return vec![[0.0; 4]; 7];
        };
        let st = shade
            .get(l.tri as usize)
            .copied()
            .unwrap_or_else(ShadeTri::zeroed);
        [
            [l.corner[0], l.corner[1], l.corner[2], l.tri as f32],
            [l.edge_a[0], l.edge_a[1], l.edge_a[2], l.threshold],
            [l.edge_b[0], l.edge_b[1], l.edge_b[2], l.alias_index as f32],
        ]
        .into_iter()
        .chain(shade_vec4s(&st))
        .map(|r| r.map(|c| if c.is_finite() { c } else { 0.0 }))
        .collect()
    };
    let record = |s: &mut String, indent: &str, l: Option<&GpuLight>| {
        let _ = writeln!(s, "array<vec4<f32>, 7>(");
        for r in light_rows(l) {
            vec4_line(s, indent, &r);
        }
        let _ = write!(s, "{indent})");
    };
    s.push_str("fn brute_light(i: u32) -> array<vec4<f32>, 7> {\n    var r = ");
    record(&mut s, "    ", lights.first());
    s.push_str(";\n");
    for (i, l) in lights.iter().enumerate().skip(1) {
        let _ = write!(s, "    if i == {i}u {{\n        r = ");
        record(&mut s, "        ", Some(l));
        s.push_str(";\n    }\n");
    }
    s.push_str("    return r;\n}\n");
    s
}

/// The hoisted triangles' tests (`bvh::hoist`) for the module [`BRUTE_DATA`] of a scene the BVH
/// traces: `positions` (as the kernels see them) with their indices in the scene, `ids`.
/// `brute_hoisted(org, dir, t_max, any_hit)` tests each in straight-line code, its
/// [`brute_force_transforms`] rows written into the call as literals (so the driver compiles
/// them as immediates, as the brute force's constants), with the brute force's rules: the
/// barycentric bounds widened by 1e-6, t in (0, t_max], the nearest kept, ties to the lower
/// index; any-hit queries return after every eight tests once something is hit. It returns
/// `brute_Hoisted` (t, the scene index or 0xffffffff, u, v), where `shaders/bvh/traverse.wgsl`
/// (shader def HOISTED) starts the BVH traversal.
pub fn hoisted_wgsl(positions: &[[Vec3; 3]], ids: &[u32]) -> String {
    use std::fmt::Write as _;
    debug_assert_eq!(positions.len(), ids.len());
    let rows = brute_force_transforms(positions);
    let mut s = String::from(
        "
struct brute_Hoisted { t: f32, tri: u32, u: f32, v: f32 }

fn brute_hoisted_test(r0: vec4<f32>, r1: vec4<f32>, r2: vec4<f32>, k: u32, org: vec3<f32>,
                      dir: vec3<f32>, best: ptr<function, brute_Hoisted>) {
    let o = org - vec3<f32>(r0.w, r1.w, r2.w);
    let t = -dot(r2.xyz, o) / dot(r2.xyz, dir);
    let p = o + t * dir;
    let u = dot(r0.xyz, p);
    let v = dot(r1.xyz, p);
    if u >= -1e-6 && v >= -1e-6 && u + v <= 1.000001 && t > 0.0 && t <= (*best).t
        && (t < (*best).t || k < (*best).tri) {
        *best = brute_Hoisted(t, k, clamp(u, 0.0, 1.0), clamp(v, 0.0, 1.0));
    }
}

fn brute_hoisted(org: vec3<f32>, dir: vec3<f32>, t_max: f32, any_hit: bool) -> brute_Hoisted {
    var best = brute_Hoisted(t_max, 0xffffffffu, 0.0, 0.0);
",
    );
    let lit = |r: &[f32; 4]| {
        format!(
            "vec4<f32>({:?}f, {:?}f, {:?}f, {:?}f)",
            r[0], r[1], r[2], r[3]
        )
    };
    for (k, (tri, id)) in rows.chunks(3).zip(ids).enumerate() {
        if k > 0 && k % 8 == 0 {
            s.push_str(
                "    if any_hit && best.tri != 0xffffffffu {\n        return best;\n    }\n",
            );
        }
        // A triangle spanning more than f32's range gets zero rows: never hit.
        let finite = tri.iter().flatten().all(|c| c.is_finite());
        let row = |i: usize| lit(if finite { &tri[i] } else { &[0.0; 4] });
        let _ = writeln!(
            s,
            "    brute_hoisted_test({}, {}, {}, {id}u, org, dir, &best);",
            row(0),
            row(1),
            row(2)
        );
    }
    s.push_str("    return best;\n}\n");
    s
}

/// A triangle's shading record as the brute-force constants carry it: (normal_a, material as an
/// f32 value), (normal_b, light_pmf), (normal_c, area), (ng, 0) — ShadeTri's own layout with the
/// material index converted (exact below 2^24).
fn shade_vec4s(st: &ShadeTri) -> [[f32; 4]; 4] {
    let [a, b, c, g] = [st.normal_a, st.normal_b, st.normal_c, st.ng];
    [
        [a[0], a[1], a[2], st.material as f32],
        [b[0], b[1], b[2], st.light_pmf],
        [c[0], c[1], c[2], st.area],
        [g[0], g[1], g[2], 0.0],
    ]
}

/// One WGSL `vec4<f32>` literal line of a constant array, f32 literals in Rust's shortest
/// round-trip form (so they parse to the same bits).
fn vec4_line(s: &mut String, indent: &str, r: &[f32; 4]) {
    use std::fmt::Write as _;
    let _ = writeln!(
        s,
        "{indent}    vec4<f32>({:?}f, {:?}f, {:?}f, {:?}f),",
        r[0], r[1], r[2], r[3]
    );
}

/// Walker's alias table for `weights` (Vose's construction): entry `i` is kept with probability
/// `threshold[i]`, else `alias[i]` is taken. Returns (threshold, alias, pmf).
pub fn alias_table(weights: &[f64]) -> (Vec<f32>, Vec<u32>, Vec<f64>) {
    let n = weights.len();
    let total: f64 = weights.iter().sum();
    let pmf: Vec<f64> = if total > 0.0 {
        weights.iter().map(|w| w / total).collect()
    } else {
        vec![1.0 / n as f64; n]
    };
    let mut scaled: Vec<f64> = pmf.iter().map(|p| p * n as f64).collect();
    let mut threshold = vec![1.0f32; n];
    let mut alias: Vec<u32> = (0..n as u32).collect();
    let (mut small, mut large): (Vec<usize>, Vec<usize>) = (0..n).partition(|&i| scaled[i] < 1.0);
    while let (Some(s), Some(&l)) = (small.pop(), large.last()) {
        threshold[s] = scaled[s] as f32;
        alias[s] = l as u32;
        scaled[l] -= 1.0 - scaled[s];
        if scaled[l] < 1.0 {
            large.pop();
            small.push(l);
        }
    }
    // What is left is 1 up to rounding.
    for i in small.into_iter().chain(large) {
        threshold[i] = 1.0;
        alias[i] = i as u32;
    }
    (threshold, alias, pmf)
}

/// Everything the kernels shade with, ready to upload.
pub struct SceneData {
    pub shade_tris: Vec<ShadeTri>,
    pub materials: Vec<GpuMaterial>,
    pub lights: Vec<GpuLight>,
}

impl SceneData {
    /// The shading data of `scene` whose triangles the kernels see at `positions` (the scene's,
    /// translated: `PreparedScene::shift`).
    pub fn new(scene: &Scene, positions: &[[Vec3; 3]]) -> Self {
        let mut shade_tris: Vec<ShadeTri> = (0..scene.triangle_count())
            .map(|i| {
                let p = &positions[i];
                let n = &scene.normals[i];
                let g = crate::geometry::triangle_normal(p);
                ShadeTri {
                    normal_a: n[0].to_array(),
                    material: scene.material_ids[i],
                    normal_b: n[1].to_array(),
                    light_pmf: 0.0,
                    normal_c: n[2].to_array(),
                    area: 0.5 * g.length(),
                    ng: g.normalize_or_zero().to_array(),
                    _pad: 0,
                }
            })
            .collect();
        let materials = scene
            .materials
            .iter()
            .map(|m| GpuMaterial {
                base_color: m.base_color.to_array(),
                emission: [
                    m.emission.x,
                    m.emission.y,
                    m.emission.z,
                    if m.double_sided { 1.0 } else { 0.0 },
                ],
                metallic: m.metallic.clamp(0.0, 1.0),
                roughness: m.roughness.clamp(0.0, 1.0),
                normal_scale: m.normal_scale,
                alpha_cutoff: match m.alpha_mode {
                    crate::scene::AlphaMode::Opaque => 0.0,
                    // A cutoff of 0 keeps every hit: that is OPAQUE's encoding too.
                    crate::scene::AlphaMode::Mask => m.alpha_cutoff.max(0.0),
                    crate::scene::AlphaMode::Blend => -1.0,
                },
                // Set from the texture layout when the scene has textures (PreparedScene).
                textures: [NO_TEXTURE; 4],
            })
            .collect();
        let weights: Vec<f64> = scene.area_lights.iter().map(|l| l.power as f64).collect();
        let (threshold, alias, pmf) = alias_table(&weights);
        let lights = scene
            .area_lights
            .iter()
            .enumerate()
            .map(|(i, l)| {
                let p = &positions[l.triangle as usize];
                shade_tris[l.triangle as usize].light_pmf = pmf[i] as f32;
                GpuLight {
                    corner: p[0].to_array(),
                    tri: l.triangle,
                    edge_a: (p[1] - p[0]).to_array(),
                    threshold: threshold[i],
                    edge_b: (p[2] - p[0]).to_array(),
                    alias_index: alias[i],
                }
            })
            .collect();
        SceneData {
            shade_tris,
            materials,
            lights,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{alias_table, brute_force_transforms};
    use glam::Vec3;

    /// Each triangle's map sends its corners to (0, 0, 0), (1, 0, 0) and (0, 1, 0), also for a
    /// small triangle far from the origin, and a point off its plane to w ≠ 0; a degenerate
    /// triangle's map has no plane (b_2 = 0).
    #[test]
    fn triangle_maps_send_the_corners_to_the_barycentric_frame() {
        let tris = [
            [
                Vec3::new(0.0, 0.0, 0.0),
                Vec3::new(1.0, 0.0, 0.0),
                Vec3::new(0.0, 1.0, 0.0),
            ],
            [
                Vec3::new(0.3, -2.0, 5.0),
                Vec3::new(-1.5, 0.25, 4.0),
                Vec3::new(2.0, 1.0, -3.0),
            ],
            [
                Vec3::new(1e3, 1e3, 1e3),
                Vec3::new(1e3 + 1e-2, 1e3, 1e3),
                Vec3::new(1e3, 1e3, 1e3 + 2e-2),
            ],
        ];
        let rows = brute_force_transforms(&tris);
        // As the shader computes it: p − p0 in f32, then the rows.
        let map = |t: usize, p: Vec3| -> [f64; 3] {
            let r = &rows[3 * t..3 * t + 3];
            let d = p - Vec3::new(r[0][3], r[1][3], r[2][3]);
            let f = |i: usize| r[i][0] * d.x + r[i][1] * d.y + r[i][2] * d.z;
            [f(0) as f64, f(1) as f64, f(2) as f64]
        };
        for (t, tri) in tris.iter().enumerate() {
            for (p, want) in tri
                .iter()
                .zip([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
            {
                let got = map(t, *p);
                for c in 0..3 {
                    assert!(
                        (got[c] - want[c]).abs() < 1e-3,
                        "triangle {t}, corner {p}: {got:?}"
                    );
                }
            }
            let n = (tri[1] - tri[0]).cross(tri[2] - tri[0]).normalize();
            let off = map(t, (tri[0] + tri[1] + tri[2]) / 3.0 + n * 0.01);
            assert!(
                off[2].abs() > 1e-4,
                "triangle {t}: a point off the plane maps to {off:?}"
            );
        }
        let flat = brute_force_transforms(&[[Vec3::ONE, Vec3::X, 2.0 * Vec3::X - Vec3::ONE]]);
        assert_eq!(flat, vec![[0.0, 0.0, 0.0, 1.0]; 3]);
    }

    /// The alias table reproduces its weights exactly: the probability of landing on `i` is
    /// (threshold_i + Σ_{j: alias_j = i} (1 − threshold_j)) / n.
    #[test]
    fn alias_table_reproduces_weights() {
        let w = [1.0, 0.0, 5.0, 2.5, 0.25, 7.0, 1e-6];
        let (t, a, pmf) = alias_table(&w);
        let n = w.len() as f64;
        let mut p = vec![0.0f64; w.len()];
        for i in 0..w.len() {
            p[i] += t[i] as f64 / n;
            p[a[i] as usize] += (1.0 - t[i] as f64) / n;
        }
        for i in 0..w.len() {
            assert!(
                (p[i] - pmf[i]).abs() < 1e-6,
                "entry {i}: {} vs {}",
                p[i],
                pmf[i]
            );
        }
    }
}
